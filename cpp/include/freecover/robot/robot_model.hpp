#pragma once
/// A serial robot arm (base link -> tip link) from a URDF: limits, forward kinematics, Jacobian.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace freecover {

/// Per-joint limits of the chain's N movable joints, in joint units (rad or m). Position limits of a
/// continuous joint are -/+infinity; every rate limit is finite and > 0 (a URDF gives no acceleration
/// or jerk: see kDefaultAccelerationPerVelocity).
struct JointLimits {
  Eigen::VectorXd lower;         ///< position, rad (m for prismatic)
  Eigen::VectorXd upper;         ///< position, rad (m for prismatic)
  Eigen::VectorXd velocity;      ///< rad/s
  Eigen::VectorXd acceleration;  ///< rad/s^2
  Eigen::VectorXd jerk;          ///< rad/s^3
};

/// A kinematic chain from base_link to tip_link. Cheap to copy (shares the immutable chain);
/// every const method is thread-safe. Joint vectors must have N finite entries (else
/// InvalidInputError); fk and fk_and_jacobian allocate nothing.
/// Default acceleration limit of a joint whose description gives none (URDF has no such field):
/// this many times its velocity limit, 1/s. Below every published ratio we know: Franka Panda
/// 3.4-7.7 (datasheet), Kinova Gen3 3.0-3.2 (user guide), UR 1.6 (ur_moveit_config's "conservative" 5 rad/s^2).
inline constexpr double kDefaultAccelerationPerVelocity = 1.5;
/// Default jerk limit of a joint whose description gives none: this many times its acceleration limit,
/// 1/s (full acceleration built up in 50 ms; the Panda's datasheet ratio is 500).
inline constexpr double kDefaultJerkPerAcceleration = 20.0;

class RobotModel {
 public:
  /// A model shipped with freecover (data/robots, embedded in the library): "panda" (datasheet
  /// kinematics and limits) or "panda_paper" (the paper's [d1, d3, a4, a5, d5, a7] = [0.3, 0.3,
  /// 0.08, -0.08, 0.3, 0.08] m; the paper gives no flange length, so the datasheet's 0.107 m is
  /// assumed). Base link panda_link0, tip link panda_link8 (the flange); acceleration and jerk limits
  /// from the datasheet. Throws RobotModelError for another name.
  static RobotModel builtin(const std::string& name);
  /// Names accepted by builtin().
  static std::vector<std::string> builtin_names();
  /// Parses a URDF file (revolute, continuous, prismatic and fixed joints between the two links);
  /// limits as in from_urdf_string. Throws RobotModelError naming the file, link or joint at fault.
  static RobotModel from_urdf_file(const std::string& path, const std::string& base_link, const std::string& tip_link);
  /// Parses URDF XML text. Position and velocity limits come from the URDF (a continuous joint has
  /// no position limits); acceleration and jerk, which URDF cannot give, get the defaults
  /// kDefaultAccelerationPerVelocity * velocity and kDefaultJerkPerAcceleration * acceleration (see
  /// limit_warnings()). Throws RobotModelError, one line naming the link or joint at fault (and
  /// urdfdom's own message): not XML, truncated XML, a duplicate link, two roots, a joint without
  /// <limit> or a velocity limit, a revolute or prismatic joint that cannot move (lower = upper), a
  /// left-over xacro construct (${...}, $(...), <xacro:...>), an unknown base or tip link.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& base_link, const std::string& tip_link);

  /// The URDF XML the model was parsed from (for builtins, the embedded file).
  const std::string& urdf() const;
  /// The name given to builtin(), or empty for a model from a URDF file or string.
  const std::string& builtin_name() const;
  const std::string& name() const;
  const std::string& base_link() const;
  const std::string& tip_link() const;
  /// Number of movable joints N.
  int dof() const;
  /// Names of the N movable joints, base to tip.
  const std::vector<std::string>& joint_names() const;
  const JointLimits& limits() const;
  /// Replaces the limits (e.g. acceleration and jerk from a sidecar) of this copy only. Throws
  /// InvalidInputError unless every vector has N entries, lower <= upper and the rates are finite and
  /// > 0. A default acceleration or jerk limit given another value stops being a default.
  void set_limits(const JointLimits& limits);
  /// A copy with `limits` in place of these, validated as set_limits().
  RobotModel with_limits(const JointLimits& limits) const;
  /// A copy whose velocity, acceleration and jerk limits are these times the factors (each finite
  /// and > 0; the job file allows (0, 1]). A default stays a default (scaled).
  RobotModel with_scaled_limits(double velocity, double acceleration, double jerk) const;
  /// Per joint, true where the acceleration limit is freecover's default, not the description's.
  const std::vector<bool>& default_acceleration() const;
  /// Per joint, true where the jerk limit is freecover's default, not the description's.
  const std::vector<bool>& default_jerk() const;
  /// One line per rate (acceleration, jerk) that has defaults, naming the joints and the rule;
  /// empty when every limit comes from the description or from the caller.
  std::vector<std::string> limit_warnings() const;
  /// True if lower - tolerance <= q <= upper + tolerance for every joint (rad or m).
  bool within_limits(const Eigen::VectorXd& q, double tolerance = 0.0) const;

  /// Pose of the tip link in the base frame.
  Eigen::Isometry3d fk(const Eigen::VectorXd& q) const;
  /// Pose in the base frame of each movable joint's frame, i.e. its child link frame (N entries),
  /// then the tip (N+1 in all). For the Panda: panda_link1..panda_link7, then panda_link8.
  std::vector<Eigen::Isometry3d> joint_frames(const Eigen::VectorXd& q) const;
  /// Geometric Jacobian of the tip origin, 6xN, base frame, linear rows (m/rad) first then angular.
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const Eigen::VectorXd& q) const;
  /// fk and jacobian in one pass (the search's hot loop); `pose` and `jac` are written, jac resized to 6xN.
  void fk_and_jacobian(const Eigen::VectorXd& q, Eigen::Isometry3d& pose,
                       Eigen::Matrix<double, 6, Eigen::Dynamic>& jac) const;

  struct Impl;

 private:
  explicit RobotModel(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
  JointLimits limits_;
  std::vector<bool> default_acceleration_;
  std::vector<bool> default_jerk_;
};

}  // namespace freecover
