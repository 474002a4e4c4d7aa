#pragma once
/// Pass run-out after Stage D: each pass continues past both of its ends along its own line, spray on,
/// so that the gun is at speed before it reaches the part and after it leaves it.

#include <freecover/path/path_planner.hpp>
#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

namespace freecover {

/// Does the straight joint-space move from `a` to `b` (rad) come too near a body?
using StepBlocked = std::function<bool(const Eigen::VectorXd& a, const Eigen::VectorXd& b)>;

struct OvershootResult {
  int ends = 0;         ///< pass ends extended
  int shortened = 0;    ///< of those, cut short of the requested length
  int returned = 0;     ///< of those, ends whose path goes back along the extension, spray off (see add_overshoot)
  int added = 0;        ///< waypoints inserted
  std::string note;     ///< which ends were cut short or go back, and why; empty when none was
};

/// Extends every pass (a maximal run of two or more consecutive waypoints of one pass, none connecting)
/// by `overshoot` m, or the end waypoint's Waypoint::run_out where that is longer, at each end where the spray stops (the path's first or last waypoint, or next to a
/// connecting move; not between a spiral's turns): the spot (the point on the end's tool axis nearest its
/// waypoint) continues along the pass's own line (Waypoint::line_chord, else the chord over its last three
/// waypoints, projected onto the surface's tangent plane there), the tool turning on at the rate (rad/m)
/// it turned over that chord, in steps no longer than the pass's own last step. Each configuration comes
/// from IK seeded with the joints continued at their rate over that chord (so the joint path has no kink
/// at the edge), else with the previous configuration, else with the end's orientation held; an extension
/// stops where the IK fails, a joint comes within 0.01 rad of a position limit, or a joint moves more than
/// `max_joint_step` rad in one step, and the note says so. Where the move between the extension's tip and
/// the path's next waypoint beyond it would jump (or be blocked) whichever way it turns, the path goes back
/// along the extension, through its own configurations in reverse (connecting: spray off; at worst to a
/// connecting copy of the end waypoint), to the first from which it can move on: the run-out Stage C counted
/// on for coverage is kept. Inserted waypoints have cell = -1, connecting = false, off_part = true, the pass's
/// number, the end's normal and uv extrapolated along the pass; `path` (poses, joints, psi and the
/// singularities' waypoint indices) is updated to match. Throws InvalidInputError when path and
/// waypoints differ in size, or for a negative or non-finite overshoot.
/// `blocked` (optional, the planner's collision check): does the straight joint move between two
/// configurations come too near a body? An extension also stops before such a step (and goes back along
/// itself where the move on to the path's next waypoint is blocked).
/// `speed` > 0 (m/s, the spot's on the passes): an extension that reaches its whole length goes on along
/// the same line, spray off (Waypoint::run_up, connecting), far enough for the spot to come up to that speed
/// before the spray comes on (or down from it after it goes off) within the joints' acceleration limits at
/// the extension's joint rate (v^2 / a, 5 mm to 5 cm), where that run-up moves on to the path's next waypoint
/// as well as the extension alone would; so the gun is at speed wherever it sprays, on the part too (a lone
/// pass step's stroke). 0: no run-up.
OvershootResult add_overshoot(const RobotModel& robot, const Eigen::Isometry3d& tool, std::vector<Waypoint>& waypoints,
                              PathResult& path, double overshoot, double max_joint_step = 0.35,
                              const StepBlocked& blocked = {}, double speed = 0.0);

/// Solves each run-out of `waypoints` (a run of off-part waypoints after a pass's last waypoint or before
/// its first, as add_overshoot inserts them, its run-up included) again from `path`'s configurations at its pass end, as
/// add_overshoot does, at the same distances and with the same checks (`blocked` included): for a path
/// whose nodes moved after add_overshoot (Stage D's node smoothing). A run-out that does not reach its
/// whole length so, or with a waypoint or its pass end flagged in `keep` (empty, or one flag per
/// waypoint), keeps its configurations; returns the number kept for a failed check. Updates path.joints
/// and path.poses (not psi). Throws InvalidInputError when path, waypoints and keep differ in size.
int resolve_run_outs(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                     PathResult& path, double max_joint_step, const StepBlocked& blocked = {},
                     const std::vector<int>& keep = {});

}  // namespace freecover
