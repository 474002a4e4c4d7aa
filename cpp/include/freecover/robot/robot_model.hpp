#pragma once
/// A serial robot arm (base link -> tip link) from a URDF: limits, forward kinematics, Jacobian.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace freecover {

/// Per-joint limits of the chain's N movable joints, in joint units (rad or m).
/// A limit that the description does not give is +infinity (lower: -infinity).
struct JointLimits {
  Eigen::VectorXd lower;         ///< position, rad (m for prismatic)
  Eigen::VectorXd upper;         ///< position, rad (m for prismatic)
  Eigen::VectorXd velocity;      ///< rad/s
  Eigen::VectorXd acceleration;  ///< rad/s^2
  Eigen::VectorXd jerk;          ///< rad/s^3
};

/// A kinematic chain from base_link to tip_link. Cheap to copy (shares the immutable chain);
/// every method is const and thread-safe.
class RobotModel {
 public:
  /// A model shipped with freecover: "panda" (datasheet) or "panda_paper" (the paper's link lengths).
  /// Base link panda_link0, tip link panda_link8 (the flange). Throws RobotModelError for another name.
  static RobotModel builtin(const std::string& name);
  /// Names accepted by builtin().
  static std::vector<std::string> builtin_names();
  /// Parses a URDF file; throws RobotModelError naming the file, link or joint at fault.
  static RobotModel from_urdf_file(const std::string& path, const std::string& base_link, const std::string& tip_link);
  /// Parses URDF XML text; throws RobotModelError naming the link or joint at fault.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& base_link, const std::string& tip_link);

  const std::string& name() const;
  const std::string& base_link() const;
  const std::string& tip_link() const;
  /// Number of movable joints N.
  int dof() const;
  /// Names of the N movable joints, base to tip.
  const std::vector<std::string>& joint_names() const;
  const JointLimits& limits() const;
  /// Replaces the limits (e.g. acceleration and jerk from a sidecar); sizes must be N.
  void set_limits(const JointLimits& limits);
  /// True if lower <= q <= upper for every joint (with a tolerance, rad).
  bool within_limits(const Eigen::VectorXd& q, double tolerance = 0.0) const;

  /// Pose of the tip link in the base frame.
  Eigen::Isometry3d fk(const Eigen::VectorXd& q) const;
  /// Pose in the base frame of each movable joint's frame (N entries), then the tip (N+1 in all).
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
};

}  // namespace freecover
