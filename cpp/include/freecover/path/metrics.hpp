#pragma once
/// The figures of the paper's Table II for a planned path and its timed trajectory, and what it omits.

#include <freecover/path/path_planner.hpp>
#include <freecover/path/spot.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/robot_model.hpp>
#include <freecover/surface/uv_grid.hpp>

namespace freecover {

struct PlanMetrics {
  double max_psi_deg = 0, avg_psi_deg = 0;   ///< tilt of a from -b over the waypoints, deg
  double max_speed_cm_s = 0, avg_speed_cm_s = 0;  ///< TCP speed over the samples (avg: time-weighted), cm/s
  double avg_accel_cm_s2 = 0;                ///< time-weighted mean |TCP acceleration|, cm/s^2
  double exec_time_min = 0;                  ///< trajectory duration, min
  double peak_joint_velocity_fraction = 0;   ///< max over joints and samples of |dq| / dq_max
  double min_joint_limit_margin = 0;         ///< rad, smallest distance to a position limit over the samples
                                             ///< (negative: a limit is exceeded)
  double pass_spacing_mean = 0;              ///< m, distance between neighbouring passes (0 if < 2 passes)
  double pass_spacing_cv = 0;                ///< coefficient of variation (std / mean) of that spacing
  double max_psi_samples_deg = 0;            ///< tilt of a from -b at the spot over the painted timed samples
                                             ///< (painted_samples: spraying, the axis on the part; check_samples' set), deg
  double max_psi_spray_off_deg = 0;          ///< the same over the samples whose axis meets the part with the spray
                                             ///< off (connecting moves, run-ups: no paint, not held to alpha), deg
  int samples_off_surface = 0;               ///< timed samples whose tool axis misses the part
  double spot_within_5pct_on_pass = 1;       ///< Trajectory::within_5pct_on_pass
  double spot_min_on_pass_m_s = 0;           ///< Trajectory::min_on_pass, m/s
};

/// Computes the metrics; `tool` is the TCP in the tip frame. The waypoints' `pass` fields give the
/// passes: the spacing is the 3D distance from each waypoint h of a pass to the polyline of the next
/// pass, counted where the nearest point lies inside that polyline (this approximates the on-surface
/// distance for a spacing small against the curvature radius). Throws InvalidInputError when the
/// sizes of path, waypoints and trajectory disagree.
PlanMetrics compute_metrics(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                            const PathResult& path, const Trajectory& trajectory);

/// Per sample (rows, m, base frame): where the spray spot lays paint, Trajectory::spot, or where the tool
/// axis misses the part (past an edge, where the spray fan still reaches it), the point `offset` m along
/// the axis (standoff_spot). `tool` is the TCP in the tip frame.
Eigen::MatrixXd spray_spot_path(const RobotModel& robot, const Eigen::Isometry3d& tool, const Trajectory& trajectory,
                                double offset);

/// The indices of `cells` whose centre (m, base frame) lies farther than `radius` (m) from the path `spot`
/// (rows, m, base frame, one per sample: spray_spot_path) while it sprays: the segments between consecutive
/// samples with spray 1 (a lone such sample counts as a point; a row with NaN breaks the path), as the gun
/// lays the coat. Throws InvalidInputError for a radius <= 0 or sizes that disagree.
std::vector<int> cells_missed_by_spot(const std::vector<UvCell>& cells, const Eigen::MatrixXd& spot,
                                      const std::vector<int>& spray, double radius);

}  // namespace freecover
