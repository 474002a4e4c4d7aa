#pragma once
/// Pass run-out after Stage D: each pass continues past both of its ends along its own line, spray on,
/// so that the gun is at speed before it reaches the part and after it leaves it.

#include <freecover/path/path_planner.hpp>
#include <freecover/path/spot.hpp>
#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

namespace freecover {

/// Does the straight joint-space move from `a` to `b` (rad) come too near a body?
using StepBlocked = std::function<bool(const Eigen::VectorXd& a, const Eigen::VectorXd& b)>;

/// The part a run-out paints where it passes over it with the spray on (a run-out Stage C lengthened over a
/// ragged boundary; a lone stroke's ends across its cell): there each pose is held to the surface as a pass's
/// is, so the painted samples keep alpha and the standoff. Past the spray (Waypoint::spray_out) it is not.
struct RunOutSurface {
  SpotFunction spot;      ///< the part along a TCP's tool axis (mesh_spot); empty: run-outs keep to their line
  double max_tilt = 0.0;          ///< rad: the most a run-out's tool axis may lean from the normal where it meets the part
  double max_offset_error = 0.0;  ///< m: the farthest it may meet the part from its reach (the end's standoff)
};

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
/// pass step's stroke). Where less than that lies past the spray (a check cut the extension or its run-up),
/// the spray goes off that much farther in along the extension, at most at the pass end, so it never switches
/// as the spot stops at the tip: not on a lone step's ends or an end Stage C lengthened (Waypoint::run_out
/// longer than `overshoot`), whose spray its coverage counts on. 0: no run-up.
/// The spray goes off Waypoint::spray_out (m in uv) out along an extension where that is shorter (a lone
/// step's ends, pattern_detail::trim_lone_sprays): a step ends there, and the waypoints beyond are run-up
/// (connecting, spray off) as past a whole extension, free to lean (no paint lands).
/// `surface` (optional): up to Waypoint::spray_out, where a pose's tool axis meets the part within half its reach of the standoff but
/// leans more than RunOutSurface::max_tilt or meets it more than max_offset_error off that reach, the
/// tool is turned toward the normal there until it leans at most max_tilt and set at the end's reach from
/// that point (the waypoint's point and normal are that point's; the run-up's too, so its
/// joints go on as the run-out's did); past the part's edge (or the spray) it is turned and moved as it was there,
/// so the joint path goes on without a jump. Without it, every pose keeps to its line. A lone step (Stage C's
/// twins at one point, pattern_detail::double_lone_steps) whose ends spray none of their run-outs so (their
/// first step, turned upright, fails a check) tries them again held no more upright than it is itself (the
/// limits raised to its own tilt and standoff error, which Stage D holds within alpha and the band): else it
/// would paint nothing.
OvershootResult add_overshoot(const RobotModel& robot, const Eigen::Isometry3d& tool, std::vector<Waypoint>& waypoints,
                              PathResult& path, double overshoot, double max_joint_step = 0.35,
                              const StepBlocked& blocked = {}, double speed = 0.0, const RunOutSurface& surface = {});

/// Solves each run-out of `waypoints` (a run of off-part waypoints after a pass's last waypoint or before
/// its first, as add_overshoot inserts them, its run-up included) again from `path`'s configurations at its pass end, as
/// add_overshoot does, at the same distances and with the same checks (`blocked` and `surface` included): for a path
/// whose nodes moved after add_overshoot (Stage D's node smoothing). A run-out that does not reach its
/// whole length so, or with a waypoint or its pass end flagged in `keep` (empty, or one flag per
/// waypoint), keeps its configurations; returns the number kept for a failed check. Updates path.joints
/// and path.poses (not psi). Throws InvalidInputError when path, waypoints and keep differ in size.
int resolve_run_outs(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                     PathResult& path, double max_joint_step, const StepBlocked& blocked = {},
                     const std::vector<int>& keep = {}, const RunOutSurface& surface = {});

}  // namespace freecover
