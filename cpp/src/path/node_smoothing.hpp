#pragma once
// The joint path through the waypoints, smoothed before it is timed. Stage B picks one configuration
// per cell on its discretised J-manifold, so neighbouring waypoints can sit at different points of
// the arm's self-motion (the Panda's J1 and J3 swinging against each other by 0.1-0.3 rad per cell
// near J2 = 0): straight joint lines with sharp corners, which the acceleration limits turn into
// slowdowns of the spray spot. Each interior configuration is moved toward the mean of its
// neighbours along the motions that keep the spot where it is: the point `offset` along the tool axis
// stays fixed, the axis turns by at most the waypoint's tilt budget, every joint stays inside its
// limits by a margin and no joint step between neighbours grows past max_joint_step.

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace freecover::detail {

struct NodeSmoothing {
  double offset = 0.10;                                    ///< m, the spot's distance along the tool axis
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame
  double limit_margin = 0.01;                              ///< rad inside each position limit
  double max_joint_step = 0.2;                             ///< rad, largest joint change between neighbours
  int sweeps = 20;                                         ///< Gauss-Seidel sweeps over the waypoints
};

/// joints: one configuration per waypoint (rad); tilt: per waypoint, how far (rad) its tool axis may
/// turn from where it is (0: the configuration stays). The first and
/// last configurations and those with `fixed[i]` nonzero (empty: none) stay; one configuration repeated at
/// consecutive waypoints stays repeated (it moves as one, or stays where one of them is fixed). Returns the smoothed
/// configurations, each with its spot point within 0.1 mm of the original's.
std::vector<Eigen::VectorXd> smooth_nodes(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                                          const std::vector<double>& tilt, const std::vector<int>& fixed,
                                          const NodeSmoothing& options);

}  // namespace freecover::detail
