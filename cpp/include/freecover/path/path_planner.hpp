#pragma once
/// Paper Section VI, Algorithm 3: tool poses (eq. 17), IK, singularity detection (eq. 18)
/// and orientation smoothing.

#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace freecover {

/// How the rotation about the approach axis is chosen.
enum class ToolRoll {
  TravelDirection,  ///< tool x along the direction of travel (default for a symmetric nozzle)
  MinimalChange,    ///< least rotation from the previous pose
};

struct PathOptions {
  double offset = 0.10;         ///< d, m
  double max_angle = 0.1745;    ///< alpha, rad
  double epsilon = 0.05;        ///< eq. 18 interpolation step, fraction of a segment
  int max_smoothing_rounds = 20;///< K in Algorithm 3
  ToolRoll roll = ToolRoll::TravelDirection;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame
  double max_joint_step = 0.35; ///< rad: a larger jump between consecutive waypoints is a joint-space singularity
};

/// A detected singularity.
struct Singularity {
  int waypoint = -1;            ///< index i: between waypoint i-1 and i
  std::string kind;             ///< "joint_limit", "ik_failed", "joint_jump", "cartesian"
  bool fixed = false;
};

struct PathResult {
  bool feasible = false;
  std::string reason;           ///< "no feasible solution at waypoint i: ..."
  int failed_waypoint = -1;
  std::vector<Eigen::Isometry3d> poses;   ///< P: TCP poses, base frame
  std::vector<Eigen::VectorXd> joints;    ///< Q
  std::vector<double> psi;                ///< rad, angle between a_i and -b_i
  std::vector<Singularity> singularities;
  int singularities_found = 0;
  int singularities_fixed = 0;
};

/// Runs Algorithm 3 over the waypoints (normals toward the tool, base frame) from q_start.
PathResult plan_path(const RobotModel& robot, const std::vector<Waypoint>& waypoints,
                     const Eigen::VectorXd& q_start, const PathOptions& options);

}  // namespace freecover
