#pragma once
/// A timed joint trajectory along the joint path at the requested tool speed, within the arm's
/// joint velocity, acceleration and jerk limits, at rest at both ends.

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace freecover {

struct TimingOptions {
  double speed = 0.10;          ///< m/s, tool (TCP) speed along the pattern, > 0
  double sample_period = 0.01;  ///< s, period of the output samples, > 0
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame
};

/// A run of consecutive segments where the limits force the tool below 99% of the requested speed.
struct Slowdown {
  int from_waypoint = 0;     ///< first waypoint of the run
  int to_waypoint = 0;       ///< last waypoint of the run (> from_waypoint)
  double speed = 0.0;        ///< m/s, lowest mean tool speed of a segment in the run
  std::string limit;         ///< what binds where the run is slowest: "velocity J4", "acceleration J2", "jerk J7"
};

struct Trajectory {
  std::vector<double> time;          ///< s, sample times: 0, sample_period, ..., and the duration
  Eigen::MatrixXd q;                 ///< samples x N, rad
  Eigen::MatrixXd dq;                ///< samples x N, rad/s
  Eigen::MatrixXd ddq;               ///< samples x N, rad/s^2
  std::vector<double> waypoint_time; ///< s, time at each waypoint (first 0, last the duration)
  std::vector<Slowdown> slowdowns;
  double duration() const { return time.empty() ? 0.0 : time.back(); }
};

/// Times the joint path `joints` (one configuration per waypoint, rad) with a C2 cubic spline through
/// every waypoint, starting and ending with zero velocity and acceleration. Segment durations start
/// from TCP path length / speed and are stretched where a joint limit would be exceeded. Throws
/// InvalidInputError for an empty path, a configuration of the wrong size, or bad options.
Trajectory time_trajectory(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                           const TimingOptions& options);

}  // namespace freecover
