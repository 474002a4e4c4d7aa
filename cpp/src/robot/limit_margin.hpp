#pragma once
// A copy of an arm whose position limits sit a margin inside the real ones (for solvers that must leave slack).

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>

namespace freecover::detail {

/// rad: Stage D keeps every joint this far inside its position limits (the IK, the run-outs). The timed
/// curve keeps each joint within the range of the waypoints around it (path/joint_curve.hpp), so this is
/// slack, not a bound it needs.
constexpr double kPathLimitMargin = 0.01;

/// The arm with each joint's limits moved margin (rad or m) inward, at most a quarter of its range.
inline RobotModel inside_limits(const RobotModel& robot, double margin) {
  RobotModel copy = robot;
  JointLimits limits = robot.limits();
  const Eigen::VectorXd inset =
      (margin * Eigen::VectorXd::Ones(robot.dof())).cwiseMin(0.25 * (limits.upper - limits.lower));
  limits.lower += inset;
  limits.upper -= inset;
  copy.set_limits(limits);
  return copy;
}

}  // namespace freecover::detail
