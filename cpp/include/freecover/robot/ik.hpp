#pragma once
/// Seeded, joint-limit-aware inverse kinematics for N-DOF chains (damped least squares).

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace freecover {

/// What the IK must match of the target tool pose.
enum class IkMode {
  Full,        ///< position and the whole orientation
  FreeToolZ,   ///< position and the tool z axis; rotation about tool z is free (a symmetric nozzle)
  ToolZCone,   ///< position; the tool z axis within cone_angle of the target's z axis, rotation about it free
};

struct IkOptions {
  IkMode mode = IkMode::Full;
  double cone_angle = 0.0;                 ///< rad, for ToolZCone
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame; the target is the TCP pose
  int max_iterations = 100;                ///< per descent (the first and each restart)
  /// Descents that end with joints pinned at a limit start again from the seed with those joints at
  /// mid-range, up to this many times (0: only the descent from the seed). A restart's answer may lie
  /// far from the seed, but only when the descent from the seed found none.
  int restarts = 2;
  /// A descent that has not met the tolerances stops once this many accepted steps in a row lowered the
  /// squared residual by less than 1 % together: it is settling into a local minimum, often along a joint
  /// limit (0: it runs all max_iterations). The failure it returns is the same kind, reached sooner.
  int stall_steps = 0;
  /// rad: where the null-space pull goes once the task is met (empty: the seed). A fixed posture makes
  /// the answer nearly a function of the target alone, so neighbouring targets get neighbouring answers
  /// whatever the route the seeds took (no drift along the self-motion toward a joint limit).
  Eigen::VectorXd posture;
  double position_tolerance = 1e-7;        ///< m
  double orientation_tolerance = 1e-6;     ///< rad
};

/// Outcome of one IK call. On failure `q` holds the best configuration found (within the limits)
/// and `reason` says why, e.g. "joint limits: panda_joint4 at its upper limit; position error ...".
struct IkResult {
  bool success = false;
  Eigen::VectorXd q;
  std::string reason;
  double position_error = 0.0;     ///< m
  double orientation_error = 0.0;  ///< rad: Full the whole rotation, FreeToolZ the z-axis angle, ToolZCone the angle beyond the cone
  int iterations = 0;              ///< trial steps taken
};

/// Solves for the TCP pose `target` (base frame; TCP = fk(q) * options.tool) starting from `seed`
/// (clamped into the limits). The answer stays within the joint limits and is the solution the
/// iteration reaches from the seed, refined toward the solution nearest the seed (for a redundant
/// arm), so consecutive calls along a path seeded from the previous answer stay on one branch. Only
/// when that iteration fails with joints at a limit do up to options.restarts deterministic restarts
/// follow (their answer, also pulled toward the seed, may lie farther from it).
/// Throws InvalidInputError for a seed of the wrong size, non-finite input or bad options.
IkResult solve_ik(const RobotModel& robot, const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                  const IkOptions& options = {});

}  // namespace freecover
