#pragma once
/// A timed joint trajectory along the joint path at the requested tool speed, within the arm's limits.

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace freecover {

struct TimingOptions {
  double speed = 0.10;       ///< m/s, tool speed along the pattern
  double sample_period = 0.01;  ///< s, period of the output samples
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
};

/// A stretch where the limits force the tool below the requested speed.
struct Slowdown {
  int from_waypoint = 0;
  int to_waypoint = 0;
  double speed = 0.0;        ///< m/s reached there
  std::string limit;         ///< "velocity J4", "acceleration J2", ...
};

struct Trajectory {
  std::vector<double> time;          ///< s, sample times
  Eigen::MatrixXd q;                 ///< samples x N, rad
  Eigen::MatrixXd dq;                ///< samples x N, rad/s
  Eigen::MatrixXd ddq;               ///< samples x N, rad/s^2
  std::vector<double> waypoint_time; ///< s, time at each waypoint
  std::vector<Slowdown> slowdowns;
  double duration() const { return time.empty() ? 0.0 : time.back(); }
};

/// Times the joint path `joints` (one configuration per waypoint) through its waypoints.
Trajectory time_trajectory(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                           const TimingOptions& options);

}  // namespace freecover
