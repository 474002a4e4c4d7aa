#pragma once
// Shared by the robot tests: random joint vectors within limits and pose comparisons.

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Geometry>
#include <random>

namespace freecover::test {

/// A uniform random configuration at least `margin` (rad) inside the limits.
inline Eigen::VectorXd random_configuration(const RobotModel& robot, std::mt19937& rng, double margin = 0.0) {
  Eigen::VectorXd q(robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    std::uniform_real_distribution<double> u(robot.limits().lower[i] + margin, robot.limits().upper[i] - margin);
    q[i] = u(rng);
  }
  return q;
}

/// Angle (rad) of the rotation between two orientations.
inline double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace freecover::test
