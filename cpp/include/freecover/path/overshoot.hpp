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
/// connecting move; not between a spiral's turns): the TCP continues along the pass's end tangent (the chord over its last three
/// waypoints, projected onto the surface's tangent plane there), orientation held, in steps no longer
/// than the pass's own last step. Each configuration comes from IK seeded with the previous one; an
/// extension stops where the IK fails, a joint comes within 0.01 rad of a position limit, or a joint
/// moves more than `max_joint_step` rad in one step, and the note says so. Where the move between the
/// extension's tip and the path's next waypoint beyond it would jump (or be blocked), the path goes back
/// along the extension, through its own configurations in reverse (connecting: spray off; at worst to a
/// connecting copy of the end waypoint), to the first from which it can move on: the run-out Stage C counted
/// on for coverage is kept. Inserted waypoints have cell = -1, connecting = false, off_part = true, the pass's
/// number, the end's normal and uv extrapolated along the pass; `path` (poses, joints, psi and the
/// singularities' waypoint indices) is updated to match. Throws InvalidInputError when path and
/// waypoints differ in size, or for a negative or non-finite overshoot.
/// `blocked` (optional, the planner's collision check): does the straight joint move between two
/// configurations come too near a body? An extension also stops before such a step (and goes back along
/// itself where the move on to the path's next waypoint is blocked).
OvershootResult add_overshoot(const RobotModel& robot, const Eigen::Isometry3d& tool, std::vector<Waypoint>& waypoints,
                              PathResult& path, double overshoot, double max_joint_step = 0.35,
                              const StepBlocked& blocked = {});

}  // namespace freecover
