#pragma once
/// The timed joint trajectory: the straight joint-space lines between the waypoint configurations with
/// C2 corner blends (each joint within its neighbouring nodes' range), timed time-optimally (TOPP-RA)
/// within the joint velocity, acceleration and jerk limits, with the spray spot held at the requested
/// speed on the passes; at rest at both ends.

#include <freecover/path/spot.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace freecover {

struct Trajectory;

struct TimingOptions {
  double speed = 0.10;          ///< m/s, spray-spot speed on the passes (the cap; connecting moves are uncapped), > 0
  double sample_period = 0.01;  ///< s, period of the output samples, > 0
  double offset = 0.10;         ///< m, d: the spot is taken this far along the tool axis where the surface is missed
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  ///< TCP in the tip frame
  /// What every painted sample (painted_samples) must hold (check_samples): where one tilts more than
  /// max_angle or meets the surface outside offset +- offset_tolerance inside a corner blend, that blend is
  /// narrowed toward the straight lines Stage B checked and the path retimed. max_angle 0: no such repair.
  double max_angle = 0.0;         ///< rad
  double offset_tolerance = 0.0;  ///< m
  /// Optional (the planner's collision check): does the motion from sample k to k + 1 of the trajectory come
  /// too near a body? The corner blends under both samples are then narrowed the same way (run-outs too).
  std::function<bool(const Trajectory&, std::size_t k)> collides;
};

/// rad per joint: how far off the straight joint-space lines between waypoints at most `max_joint_step`
/// apart (rad, any joint) a check of the timed samples looks, once every blend under a `collides` sample is
/// narrowed as far as the timer goes: the blends' departure (each at most a third of that step, cut 4^6-fold;
/// two per line), plus twice the bow of a sample interval off its chord (sample_period^2 / 8 times the
/// acceleration limit; 0 for a joint without a finite one): once for the samples' chords, once for the
/// margin the check keeps around them.
Eigen::VectorXd narrowed_curve_deviation(const RobotModel& robot, const TimingOptions& options, double max_joint_step);

/// A run of pass samples where the spot moves below 95% of the requested speed (the start from rest
/// and the final stop are left out).
struct Slowdown {
  int from_waypoint = 0;     ///< waypoint where the run starts (it lies between this one and the next)
  int to_waypoint = 0;       ///< waypoint after the run's end (> from_waypoint)
  double speed = 0.0;        ///< m/s, lowest spot speed in the run
  std::string limit;         ///< the limit used most over the run: "velocity J4", "acceleration J2", "jerk J7"
  /// Why the spot is slow there: kRunUpTooShortAtEnd (the run ends where the spray goes off while the spot is
  /// still slowing for the move after it), kRunUpTooShortAtStart (it starts where the spray comes on before
  /// the spot is up to speed), else kJointLimitOnPass (`limit` slows it on the pass itself).
  std::string reason;
};

inline constexpr const char* kRunUpTooShortAtEnd = "run-up too short: the spray goes off while the spot slows down";
inline constexpr const char* kRunUpTooShortAtStart = "run-up too short: the spray comes on before the spot is up to speed";
inline constexpr const char* kJointLimitOnPass = "a joint limit on the pass";

struct Trajectory {
  std::vector<double> time;          ///< s, sample times: 0, sample_period, ..., and the duration
  Eigen::MatrixXd q;                 ///< samples x N, rad
  Eigen::MatrixXd dq;                ///< samples x N, rad/s
  Eigen::MatrixXd ddq;               ///< samples x N, rad/s^2
  Eigen::MatrixXd jerk;              ///< samples x N, rad/s^3 (where it jumps, the value just after the sample)
  std::vector<int> spray;            ///< per sample: 1 on a pass, 0 on a connecting move
  Eigen::MatrixXd spot;              ///< samples x 3, m, base frame: where the tool axis meets the surface (NaN: missed)
  std::vector<double> spot_speed;    ///< m/s per sample: spot travel from the previous sample / period (0 at the first, NaN: missed)
  std::vector<double> psi;           ///< rad per sample: tool axis against -normal at the spot (NaN: missed)
  std::vector<double> offset;        ///< m per sample: TCP to spot along the tool axis (NaN: missed)
  std::vector<double> waypoint_time; ///< s, time at each waypoint (first 0, last the duration)
  std::vector<Slowdown> slowdowns;
  /// Share of the spot's pass length travelled within +-5 % of the speed, over the steps between two
  /// painted samples (painted_samples: spraying, the axis on the part; a run-out past the part's edge,
  /// where the axis misses it, is left out), as are min_on_pass and the slowdowns.
  double within_5pct_on_pass = 1.0;
  double min_on_pass = 0.0;          ///< m/s, lowest spot speed on the passes, start from rest and final stop left out
  int rescale_rounds = 0;            ///< times the limits were lowered locally before every sample held
  int narrowed_blends = 0;           ///< corner blends narrowed so that the on-part samples hold max_angle and the offset, or clear the bodies (collides)
  double stretch = 1.0;              ///< uniform slowdown applied at the end (1: none)
  std::string fault;                 ///< non-empty when some sample still exceeds a rate limit (which, where)
  double duration() const { return time.empty() ? 0.0 : time.back(); }
};

/// Times the joint path `joints` (one configuration per waypoint, rad). spray[i] (empty: all 1) says
/// whether waypoint i lies on a pass; a segment sprays when both its ends do, and there the spot
/// speed is capped at options.speed. The geometric path is the polyline through the configurations,
/// over a parameter that grows with the spot's arc length (`spot`, empty: standoff_spot(options.offset),
/// also used where it misses), with each interior corner rounded by a C2 blend over half the shorter
/// neighbouring interval: it passes within |slope change| * blend half-width / 6 rad per joint of each
/// interior waypoint (at most a twelfth of the two joint steps there), keeps every joint within the
/// range of the waypoints around it (so within the position limits they keep) and is the straight line
/// Stage B checked elsewhere (path/joint_curve.hpp); TOPP-RA (Pham & Pham 2018) gives the time-optimal profile under the velocity and
/// acceleration limits and the cap, a moving average over 1.25 * max(2 a_max / j_max) seconds bounds
/// the jerk, and where samples still exceed a limit the limits are lowered there and the profile
/// recomputed (a uniform slowdown is the last resort). Every sample is within the limits. Throws
/// InvalidInputError for an empty path, a configuration of the wrong size, a spray list of the wrong
/// size, or bad options.
Trajectory time_trajectory(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                           const std::vector<int>& spray, const TimingOptions& options, const SpotFunction& spot = {});

/// The waypoint a trajectory is at or past at `time` (s), given Trajectory::waypoint_time: the last whose
/// time is <= it, or 0.
int waypoint_at(const std::vector<double>& waypoint_time, double time);

/// Per sample: 1 where the gun paints the part: it sprays (Trajectory::spray) and its tool axis meets the
/// surface (Trajectory::offset finite), whatever the waypoints around it are (a run-out or a lone stroke's
/// lead-in over the part is painted, one past its edge is not); else 0. The one "on the part" of the
/// alpha and standoff checks, the spot-speed figure and the samples' tilt.
std::vector<char> painted_samples(const Trajectory& trajectory);

/// The samples (indices, ascending) check_samples faults: painted ones (painted_samples) whose tool axis
/// meets the surface farther than tolerance (m) from offset (m) or tilts more than max_angle (rad).
std::vector<size_t> violating_samples(const Trajectory& trajectory, double offset, double tolerance, double max_angle);

/// check_samples' message for the violating samples `bad` (indices, ascending, as violating_samples gives
/// them); empty when `bad` is.
std::string describe_violations(const Trajectory& trajectory, const std::vector<size_t>& bad, double offset,
                                double tolerance, double max_angle);

/// The first painted sample (painted_samples) where the tool axis meets the surface farther than tolerance
/// (m) from offset (m), or tilts more than max_angle (rad) from -normal: names the time and the waypoints
/// around it and counts the others. Samples whose axis misses the part (past an edge;
/// PlanMetrics::samples_off_surface counts them) or whose spray is off (they lay no paint;
/// PlanMetrics::max_psi_spray_off_deg reports their tilt) are not judged. Empty when every sample holds.
std::string check_samples(const Trajectory& trajectory, double offset, double tolerance, double max_angle);

}  // namespace freecover
