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

/// How the rotation about the approach axis (tool z) is chosen at each waypoint.
/// Both rules start from the TCP orientation of the start configuration and are deterministic.
enum class ToolRoll {
  TravelDirection,  ///< tool x along the line of travel (h_{i+1} - h_{i-1}), sign kept from the previous pose,
                    ///< so reversing raster passes do not turn the tool; for tools that are not symmetric
  MinimalChange,    ///< the smallest rotation that takes the previous pose's z to the new approach
                    ///< (default: the smoothest motion for a symmetric nozzle); where the IK cannot
                    ///< follow that roll without a singular segment (e.g. J7 at its limit), the roll
                    ///< the arm reaches with it free is taken instead
};
/// Parses "travel_direction" / "minimal_change"; throws InvalidInputError otherwise.
ToolRoll tool_roll_from_string(const std::string& name);
const char* to_string(ToolRoll roll);

struct PathOptions {
  double offset = 0.10;          ///< d, m, standoff along the approach (>= 0)
  double max_angle = 0.1745;     ///< alpha, rad, largest allowed angle between a_i and -b_i, in [0, pi/2)
  double epsilon = 0.05;         ///< eq. 18 interpolation step, fraction of a segment, in (0, 1]
  int max_smoothing_rounds = 20; ///< K in Algorithm 3, smoothing rounds allowed per singularity (>= 0)
  int smoothing_window = 10;     ///< waypoints i, i-1, ... re-oriented by one round (>= 1); >= M is the
                                 ///< paper's sweep back to the first waypoint
  ToolRoll roll = ToolRoll::MinimalChange;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame, z = approach
  double max_joint_step = 0.35;  ///< rad: a larger jump of any joint between consecutive waypoints is a
                                 ///< joint-space singularity (the IK switched branch)
};

/// A detected singularity.
struct Singularity {
  int waypoint = -1;            ///< index i: between waypoint i-1 and i (0: the first waypoint itself)
  std::string kind;             ///< "joint_limit", "ik_failed", "joint_jump", "cartesian"
  bool fixed = false;           ///< removed by orientation smoothing
};

struct PathResult {
  bool feasible = false;
  std::string reason;           ///< "no feasible solution at waypoint i: ..." when not feasible
  int failed_waypoint = -1;     ///< index of the waypoint that could not be fixed, -1 when feasible
  /// The per-waypoint arrays hold all M waypoints when feasible, else the planned prefix before
  /// failed_waypoint; in both cases fk(joints[i]) * tool == poses[i].
  std::vector<Eigen::Isometry3d> poses;   ///< P: TCP poses E_i, base frame; z axis = approach a_i
  std::vector<Eigen::VectorXd> joints;    ///< Q, rad
  std::vector<double> psi;                ///< rad, angle between a_i and -b_i (<= max_angle)
  std::vector<Singularity> singularities; ///< every detection, in order
  int singularities_found = 0;  ///< detections on the initial path and while fixing (paper Table I)
  int singularities_fixed = 0;  ///< of those, removed by smoothing
  /// The planner's node smoothing before timing (path/node_smoothing.hpp): empty when the timed path is
  /// the smoothed one, else why Stage B's own nodes were timed instead.
  std::string smoothing_refused;
  int smoothing_held = 0;  ///< waypoints the smoothing left at Stage B's nodes, where its curve broke a check
};

/// Runs Algorithm 3 over the waypoints (h_i and b_i in the base frame, b toward the tool) from
/// q_start (rad; the first waypoint's IK is seeded from it). Every configuration stays 0.01 rad
/// inside the position limits (the timed curve keeps each joint within its waypoints' range). Throws
/// InvalidInputError for bad options, an empty path, non-finite points or normals, or a q_start of
/// the wrong size.
PathResult plan_path(const RobotModel& robot, const std::vector<Waypoint>& waypoints,
                     const Eigen::VectorXd& q_start, const PathOptions& options);

/// As above, with cell_seeds[c] a configuration known to reach uv cell c (rad; Stage B's
/// FeasibilityResult::cell_q, an empty vector for none). Each waypoint's IK is seeded from the
/// previous configuration; where that gives a singular segment (a jump, a limit, eq. 18) it is
/// retried from the seed of the waypoint's cell before it counts as a singularity. Waypoints whose
/// cell has no seed (Waypoint::cell out of range, or a vector of the wrong size) have no retry.
PathResult plan_path(const RobotModel& robot, const std::vector<Waypoint>& waypoints,
                     const Eigen::VectorXd& q_start, const PathOptions& options,
                     const std::vector<Eigen::VectorXd>& cell_seeds);

/// Stage D on a graph whose edges compose (SearchVariant::Continuation): each waypoint's configuration is
/// the node of its cell (`cell_q`, Stage B's FeasibilityResult::cell_q, rad), so consecutive waypoints,
/// which the pattern keeps on linked cells, are joined by the straight joint motions Stage B checked
/// against offset, alpha and the limits. Poses are the TCP poses of those nodes (the aimed point on the
/// cell centre, the tool axis on the normal or tilted within alpha). Not feasible at the first waypoint
/// whose cell has no node or whose joints move more than options.max_joint_step from the previous one.
PathResult follow_graph(const RobotModel& robot, const std::vector<Waypoint>& waypoints,
                        const std::vector<Eigen::VectorXd>& cell_q, const PathOptions& options);

}  // namespace freecover
