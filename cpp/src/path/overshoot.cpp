#include <freecover/error.hpp>
#include <freecover/path/overshoot.hpp>
#include <freecover/robot/ik.hpp>
#include "robot/limit_margin.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <tuple>

namespace freecover {
namespace {

using detail::kPathLimitMargin;
constexpr int kTangentChord = 2;       // waypoints back from a pass end over which its tangent is taken
constexpr std::size_t kListedEnds = 5; // shortened ends named in the note
// The spray-off run-up past an extension: at least 5 mm (a rate the joints barely change at still needs the
// blend and the jerk filter's window), at most 5 cm (the farther out, the likelier an IK or limit stops it).
constexpr double kMinRunUp = 0.005;
constexpr double kMaxRunUp = 0.05;

struct Extension {
  std::vector<Waypoint> waypoints;  // outward from the pass end
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::VectorXd> joints;
  std::string stopped;  // why it is shorter than requested, empty if it is not
  double requested = 0.0;  // m asked for
  double length = 0.0;     // m reached, spray on (the run-up beyond it left out)
  std::size_t sprayed = 0; // of `waypoints`, the first ones (the overshoot; spray on up to the line's spray_end)
  // The way back along the extension, spray off, where the move between its tip and the path's next
  // waypoint would jump or be blocked: indices into `waypoints` from the tip inward, -1 for the end itself.
  std::vector<int> back;
};

bool near_limit(const RobotModel& robot, const Eigen::VectorXd& q) {
  const JointLimits& lim = robot.limits();
  return ((q - lim.lower).array() < kPathLimitMargin).any() || ((lim.upper - q).array() < kPathLimitMargin).any();
}

double largest_step(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

bool on_pass(const Waypoint& w) { return !w.connecting && !w.off_part; }

// The pass waypoint up to kTangentChord back from the pass end `end` (`outward` +1 for a run-out, -1 for a
// lead-in), over which its tangent and rotation rate are taken; `end` itself where the pass has no other.
int inner_of(const std::vector<Waypoint>& waypoints, int end, int outward) {
  int inner = end;
  for (int k = 1; k <= kTangentChord; ++k) {
    const int i = end - k * outward;
    if (i < 0 || i >= static_cast<int>(waypoints.size()) || !on_pass(waypoints[i]) ||
        waypoints[i].pass != waypoints[end].pass)
      break;
    inner = i;
  }
  return inner;
}

// A run-out's motion: its spot continues the pass along its end tangent, its tool turns on at the rate
// the pass turned over its last chord, and its joints are first sought near the joint motion continued
// at the pass's last rate, so the joint path goes on across the edge without a kink.
struct RunOutLine {
  Eigen::Vector3d spot;      // m, base frame: the point on the end's tool axis nearest its waypoint
  Eigen::Vector3d along;     // unit, base frame
  Eigen::Vector3d rate;      // rad/m, base frame: rotation vector per m along the line
  Eigen::Matrix3d rotation;  // the end's tool orientation
  double reach = 0.0;        // m from the TCP to `spot` along the tool axis
  Eigen::VectorXd q, dq;     // rad and rad/m: the end's joints and their rate over the last chord
  Eigen::Vector2d uv_per_m;
  double last_step = 0.0;    // m, the pass's step at its end
  const RunOutSurface* surface = nullptr;  // the part, where the run-out paints it (null: the line alone)
  double spray_end = std::numeric_limits<double>::infinity();  // m out along the line the spray stays on
};

// Where a run-out cannot go on as the pass did (a joint limit, a jump to the next waypoint, a collision),
// it tries less: the turn with the joints nearest the previous step, then the end's orientation held.
enum class Continuation { TurnAndJoints, Turn, Hold };
constexpr Continuation kContinuations[] = {Continuation::TurnAndJoints, Continuation::Turn, Continuation::Hold};

// The run-out line of pass end `end` (inner neighbour `inner`): along the pass's own line where Stage C gave
// it (Waypoint::line_chord), else along the waypoints' chord; the rates are the pass's over that chord.
std::optional<RunOutLine> line_of(const std::vector<Waypoint>& waypoints, const PathResult& path, int end, int inner,
                                  const RunOutSurface& surface) {
  const Waypoint& w = waypoints[end];
  const Eigen::Vector3d n = w.normal.normalized();
  const double chord_length = (w.point - waypoints[inner].point).norm();
  const bool own_line = w.line_chord.norm() > 0;
  Eigen::Vector3d chord = own_line ? w.line_chord : Eigen::Vector3d(w.point - waypoints[inner].point);
  const Eigen::Vector2d uv_chord = own_line ? w.line_chord_uv : Eigen::Vector2d(w.uv - waypoints[inner].uv);
  const double line_length = chord.norm();
  chord -= chord.dot(n) * n;
  if (chord.norm() < 1e-9 || line_length < 1e-9) return std::nullopt;
  RunOutLine line;
  const Eigen::Isometry3d& pose = path.poses[end];
  const Eigen::Vector3d axis = pose.linear().col(2);
  line.reach = (w.point - pose.translation()).dot(axis);
  line.spot = pose.translation() + line.reach * axis;
  line.along = chord.normalized();
  line.rotation = pose.linear();
  line.q = path.joints[end];
  line.dq = Eigen::VectorXd::Zero(line.q.size());
  line.rate.setZero();
  if (chord_length >= 1e-9) {  // a pass of one point (the end its own inner) turns at no rate
    const Eigen::AngleAxisd turn(pose.linear() * path.poses[inner].linear().transpose());
    line.rate = turn.angle() * turn.axis() / chord_length;
    line.dq = (path.joints[end] - path.joints[inner]) / chord_length;
  }
  line.uv_per_m = uv_chord / line_length;
  const int outward = inner < end ? 1 : -1;
  line.last_step = (w.point - waypoints[end - outward].point).norm();
  // A lone step doubled by Stage C is its own inner neighbour: it steps as a pass whose line's chord (to
  // its pass's next piece, two cells or more) spans two steps would, not in the 1 mm floor.
  if (line.last_step < 1e-9) line.last_step = 0.5 * line_length;
  if (surface.spot) line.surface = &surface;
  const double uv_rate = line.uv_per_m.norm();
  if (std::isfinite(w.spray_out)) line.spray_end = uv_rate > 1e-9 ? w.spray_out / uv_rate : w.spray_out;
  return line;
}

// Where the tool axis of `pose` meets the part within half the reach of the standoff (the surface the pass
// is on, not one past an edge), or nullopt (also without a surface).
std::optional<Spot> part_under(const RunOutLine& line, const Eigen::Isometry3d& pose) {
  if (!line.surface) return std::nullopt;
  std::optional<Spot> hit = line.surface->spot(pose);
  if (hit && std::abs(hit->distance - line.reach) > 0.5 * line.reach) hit.reset();
  return hit;
}

// `pose` held to the part at `hit`, where its tool axis meets it: where it leans more than
// RunOutSurface::max_tilt from the normal there or meets it farther than max_offset_error from its reach,
// the tool turned toward the normal until it leans at most max_tilt, and moved along its axis to the reach
// from that point; else as it is (the less a run-out turns, the faster it goes).
Eigen::Isometry3d held_at(const RunOutLine& line, const Eigen::Isometry3d& pose, const Spot& hit) {
  const double tilt = spot_tilt(pose, hit);
  if (tilt <= line.surface->max_tilt && std::abs(hit.distance - line.reach) <= line.surface->max_offset_error)
    return pose;
  Eigen::Isometry3d out = pose;
  const Eigen::Vector3d turn = pose.linear().col(2).cross(-hit.normal.normalized());
  if (tilt > line.surface->max_tilt && turn.norm() > 1e-12)
    out.linear() = Eigen::AngleAxisd(tilt - line.surface->max_tilt, turn.normalized()) * pose.linear();
  out.translation() = hit.point - line.reach * out.linear().col(2);
  return out;
}

// m, base frame: the point the line's reach out along the tool axis of `pose`.
Eigen::Vector3d aimed_at(const RunOutLine& line, const Eigen::Isometry3d& pose) {
  return pose.translation() + line.reach * pose.linear().col(2);
}

// The pose d m out along `line` as `how` moves it, before it is held to the part.
Eigen::Isometry3d line_pose(const RunOutLine& line, double d, Continuation how) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const double angle = how == Continuation::Hold ? 0.0 : d * line.rate.norm();
  pose.linear() = angle > 0 ? Eigen::AngleAxisd(angle, line.rate.normalized()) * line.rotation : line.rotation;
  pose.translation() = line.spot + d * line.along - line.reach * pose.linear().col(2);
  return pose;
}

constexpr int kEdgeBisections = 12;  // the part's edge along a run-out to 1/4096 of its distance

// How the part holds the line's pose d m out (line_pose): the turn (base frame) and the shift of the point it
// aims at that held_at gives it where its axis meets the part; past the part's edge, those at the edge (the
// farthest point of the line before d where the axis meets it, by bisection); none where it never does.
// Past the line's spray_end (spray off: no paint, free to lean), those there.
struct Hold {
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  // m
};
Hold hold_at(const RunOutLine& line, double d, Continuation how) {
  const auto hold = [&](const Eigen::Isometry3d& pose, const Spot& hit) {
    const Eigen::Isometry3d held = held_at(line, pose, hit);
    return Hold{held.linear() * pose.linear().transpose(), aimed_at(line, held) - aimed_at(line, pose)};
  };
  d = std::min(d, line.spray_end);
  const Eigen::Isometry3d pose = line_pose(line, d, how);
  if (const std::optional<Spot> hit = part_under(line, pose)) return hold(pose, *hit);
  double on = 0.0, off = d;
  Hold out;
  for (int i = 0; i < kEdgeBisections; ++i) {
    const double middle = 0.5 * (on + off);
    const Eigen::Isometry3d p = line_pose(line, middle, how);
    if (const std::optional<Spot> hit = part_under(line, p)) {
      on = middle;
      out = hold(p, *hit);
    } else {
      off = middle;
    }
  }
  return out;
}

// The pose d m out along `line`: held to the part (held_at) where its axis meets it (part_under); past the
// part's edge, turned and shifted as it was held there (hold_at), so the tool goes on across the edge
// without a jump and the samples that leave the part lean no more than the last ones on it.
Eigen::Isometry3d pose_at(const RunOutLine& line, double d, Continuation how) {
  const Eigen::Isometry3d pose = line_pose(line, d, how);
  if (!line.surface) return pose;
  const Hold hold = hold_at(line, d, how);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = hold.turn * pose.linear();
  out.translation() = aimed_at(line, pose) + hold.shift - line.reach * out.linear().col(2);
  return out;
}

// `q` with each joint at least kLimitSeedMargin inside its position limits: an IK seed that lets the arm's
// self-motion turn a joint near its limit away from it, where a seed at the limit keeps it there.
constexpr double kLimitSeedMargin = 0.1;  // rad
Eigen::VectorXd inside_limits(const RobotModel& robot, const Eigen::VectorXd& q) {
  const JointLimits& lim = robot.limits();
  Eigen::VectorXd out = q;
  for (int j = 0; j < robot.dof(); ++j)
    if (lim.upper[j] - lim.lower[j] > 2 * kLimitSeedMargin)
      out[j] = std::clamp(q[j], lim.lower[j] + kLimitSeedMargin, lim.upper[j] - kLimitSeedMargin);
  return out;
}

// The configuration d m out along `line`, one step on from `previous`: IK sought near the continued joint
// motion (TurnAndJoints), then near `previous`, then (where `previous` is within kLimitSeedMargin of a position
// limit) near it moved inside; `why` empty when one passes the kinematic checks, else why none does.
Eigen::VectorXd step_out(const RobotModel& robot, const Eigen::Isometry3d& tool, const RunOutLine& line, double d,
                         Continuation how, const Eigen::VectorXd& previous, double max_joint_step, std::string& why) {
  IkOptions ik;
  ik.mode = IkMode::Full;
  ik.tool = tool;
  const Eigen::Isometry3d pose = pose_at(line, d, how);
  const Eigen::VectorXd continued = line.q + d * line.dq;
  const Eigen::VectorXd inside = inside_limits(robot, previous);
  std::vector<const Eigen::VectorXd*> seeds = {&previous};
  if (how == Continuation::TurnAndJoints) seeds.insert(seeds.begin(), &continued);
  if (inside != previous) seeds.push_back(&inside);
  for (const Eigen::VectorXd* seed : seeds) {
    const IkResult r = solve_ik(robot, pose, *seed, ik);
    if (!r.success) why = "IK: " + r.reason;
    else if (near_limit(robot, r.q)) why = "a joint within 0.01 rad of its position limit";
    else if (largest_step(r.q, previous) > max_joint_step) why = "a joint jump";
    else {
      why.clear();
      return r.q;
    }
  }
  return previous;
}

// Can the path move on from `from` to `next` (rad): no joint farther than `max_joint_step`, and not blocked?
bool can_move_on(const Eigen::VectorXd& from, const Eigen::VectorXd& next, double max_joint_step,
                 const StepBlocked& blocked) {
  return largest_step(from, next) <= max_joint_step && !(blocked && blocked(from, next));
}

struct RunOut {
  std::vector<Eigen::VectorXd> joints;
  std::vector<Eigen::Isometry3d> poses;
  std::string stopped;  // why it is shorter than asked, empty if it is not
  bool moves_on = false;  // its tip reaches `beyond` without a jump or a collision (checked run-outs only)
  Continuation how = Continuation::TurnAndJoints;

  void give_back(const char* why) {
    joints.pop_back();
    poses.pop_back();
    stopped = why;
  }
};

// The run-out at `distances` (m, ascending) out along `line` as `how` moves it, up to the first step that
// fails a check, and whether its tip moves on to `beyond` (null: nothing follows) without a jump or a
// collision. The collision checks (the costly ones) run only on a run-out of at least `at_least` steps:
// a shorter one is not kept.
RunOut solve_run_out(const RobotModel& robot, const Eigen::Isometry3d& tool, const RunOutLine& line,
                     const std::vector<double>& distances, Continuation how, const Eigen::VectorXd* beyond,
                     double max_joint_step, const StepBlocked& blocked, std::size_t at_least) {
  RunOut out;
  out.how = how;
  Eigen::VectorXd q = line.q;
  for (double d : distances) {
    q = step_out(robot, tool, line, d, how, q, max_joint_step, out.stopped);
    if (!out.stopped.empty()) break;
    out.joints.push_back(q);
    out.poses.push_back(pose_at(line, d, how));
  }
  if (out.joints.size() < at_least) return out;
  if (blocked)
    for (std::size_t k = 0; k < out.joints.size(); ++k)
      if (blocked(k == 0 ? line.q : out.joints[k - 1], out.joints[k])) {
        while (out.joints.size() > k) out.give_back("a collision");
        break;
      }
  out.moves_on = beyond == nullptr || can_move_on(out.joints.empty() ? line.q : out.joints.back(), *beyond,
                                                    max_joint_step, blocked);
  return out;
}

// The fewest steps a later try needs to beat `best`: more steps, or as many and moving on.
std::size_t steps_to_beat(const RunOut& best) { return best.joints.size() + (best.moves_on ? 1 : 0); }

// The first continuation (kContinuations) that reaches every distance and moves on, else the one that
// reaches farthest (moving on breaks a tie); with `whole`, only a run-out that reaches every distance counts.
RunOut best_run_out(const RobotModel& robot, const Eigen::Isometry3d& tool, const RunOutLine& line,
                    const std::vector<double>& distances, const Eigen::VectorXd* beyond, double max_joint_step,
                    const StepBlocked& blocked, bool whole) {
  RunOut best;
  bool first = true;
  for (Continuation how : kContinuations) {
    const std::size_t size = best.joints.size();
    const std::size_t at_least = whole ? distances.size() : first ? 1 : steps_to_beat(best);
    RunOut r = solve_run_out(robot, tool, line, distances, how, beyond, max_joint_step, blocked, at_least);
    if (first || r.joints.size() > size || (r.joints.size() == size && r.moves_on && !best.moves_on))
      best = std::move(r);
    first = false;
    if (best.stopped.empty() && best.moves_on) break;
  }
  return best;
}

// m of spray-off run-up over which the spot comes up to (or down from) `speed` m/s along an extension whose
// joints move `rate` rad per m of spot travel: v^2 / a, twice what a steady acceleration a needs (for the
// corner blend at its tip and the jerk filter), a the spot acceleration the joints' acceleration limits
// allow at that rate; within [kMinRunUp, kMaxRunUp].
double run_up_length(const RobotModel& robot, const Eigen::VectorXd& rate, double speed) {
  double acceleration = std::numeric_limits<double>::infinity();
  for (int j = 0; j < robot.dof(); ++j)
    if (rate[j] > 0) acceleration = std::min(acceleration, robot.limits().acceleration[j] / rate[j]);
  return std::clamp(speed * speed / acceleration, kMinRunUp, kMaxRunUp);
}

// The spray goes off `spray_end` m out along an extension stepped at `distances` (m, ascending, `step` apart;
// a lone step's ends, Waypoint::spray_out): a step ends there, the rest of the extension spray-off run-up.
// The step nearest it moves onto it where it lies within kSnapShare of a step, and a spray_end that near the
// pass end sprays none of the extension, so no step is shorter than that share: a step of a hair's length
// between spray on and off is a corner the timer's blend turns in no distance (the profile stalls there).
// Returns where the spray goes off (0: at the end, past the last distance: all of it sprays).
constexpr double kSnapShare = 0.25;
double spray_off_step(std::vector<double>& distances, double step, double spray_end) {
  if (!(spray_end < distances.back())) return spray_end;
  if (spray_end < kSnapShare * step) return 0.0;
  const auto nearest = std::min_element(distances.begin(), distances.end(), [&](double a, double b) {
    return std::abs(a - spray_end) < std::abs(b - spray_end);
  });
  if (std::abs(*nearest - spray_end) <= kSnapShare * step) *nearest = spray_end;
  else distances.insert(std::lower_bound(distances.begin(), distances.end(), spray_end), spray_end);
  return spray_end;
}

// Of an extension of `reached` steps at `distances` (m, ascending) whose first `sprayed` spray, how many spray
// so that `up` m of spray-off run-up lie between the spray's switch and the tip (the switch moved inward
// along the extension, at most to the pass end): the spot is at speed where the spray goes on or off.
std::size_t spray_switch(const std::vector<double>& distances, std::size_t reached, std::size_t sprayed, double up) {
  const auto at = [&](std::size_t k) { return k == 0 ? 0.0 : distances[k - 1]; };  // m out where k steps end
  while (sprayed > 0 && at(reached) - at(sprayed) < up - 1e-9) --sprayed;
  return sprayed;
}

// The run-out from waypoint `end` of a pass whose inner neighbour (kTangentChord back, or fewer) is `inner`,
// at least `min_length` m long (the overshoot) or as far as its Waypoint::run_out reaches in uv;
// `beyond` is the path's next waypoint past the end (-1 for none), which the path must move on to. With
// `speed` > 0 a spray-off run-up (run_up_length) goes on past it where the extension reached its whole length.
Extension extend(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                 const PathResult& path, int end, int inner, int beyond, double min_length, double max_joint_step,
                 const StepBlocked& blocked, double speed, const RunOutSurface& surface) {
  Extension ext;
  const std::optional<RunOutLine> line = line_of(waypoints, path, end, inner, surface);
  if (!line) {
    ext.stopped = "no pass direction";
    return ext;
  }
  // Waypoint::run_out is m in uv: the TCP travels what reaches that far in uv.
  const Waypoint& w = waypoints[end];
  const double uv_rate = line->uv_per_m.norm();
  const double overshoot = std::max(min_length, uv_rate > 1e-9 ? w.run_out / uv_rate : w.run_out);
  ext.requested = overshoot;
  const int steps = std::max(1, static_cast<int>(std::ceil(overshoot / std::max(line->last_step, 1e-3) - 1e-9)));
  std::vector<double> distances;
  for (int s = 1; s <= steps; ++s) distances.push_back(overshoot * s / steps);
  const double spray_end = spray_off_step(distances, overshoot / steps, line->spray_end);
  const std::size_t spray_steps = static_cast<std::size_t>(
      std::upper_bound(distances.begin(), distances.end(), spray_end + 1e-9) - distances.begin());
  const Eigen::VectorXd* next = beyond >= 0 ? &path.joints[beyond] : nullptr;
  RunOut r = best_run_out(robot, tool, *line, distances, next, max_joint_step, blocked, false);
  ext.stopped = r.stopped;
  ext.sprayed = r.joints.size();
  double up = 0.0;  // m of spray-off run-up the spot needs to reach (or leave) the speed
  if (speed > 0 && !r.joints.empty())
    up = run_up_length(robot, (r.joints.back() - line->q).cwiseAbs() / distances[r.joints.size() - 1], speed);
  if (up > 0 && r.stopped.empty()) {
    const int up_steps = std::max(1, static_cast<int>(std::ceil(up / (overshoot / steps) - 1e-9)));
    std::vector<double> longer = distances;
    for (int s = 1; s <= up_steps; ++s) longer.push_back(overshoot + up * s / up_steps);
    // As the spray-on part goes on (the same continuation): a run-up never changes it.
    RunOut u = solve_run_out(robot, tool, *line, longer, r.how, next, max_joint_step, blocked, distances.size() + 1);
    if (u.joints.size() > distances.size() && (u.moves_on || !r.moves_on)) r = std::move(u);
    distances = std::move(longer);
  }
  ext.joints = std::move(r.joints);
  ext.poses = std::move(r.poses);
  // Stage C counts on all of a lengthened run-out and of a lone step's spray; the rest of an overshoot paints
  // past the part's edge and may give its spray up to a run-up the extension is too short for.
  const bool covers = std::isfinite(line->spray_end) || w.run_out > min_length + 1e-9;
  std::size_t switch_at = std::min(ext.sprayed, spray_steps);
  if (up > 0 && !covers) switch_at = spray_switch(distances, ext.joints.size(), switch_at, up);
  for (std::size_t s = 0; s < ext.joints.size(); ++s) {
    const double d = distances[s];
    const bool run_up = s >= switch_at;
    Waypoint x = w;
    x.cell = -1;
    x.face = -1;
    x.connecting = run_up;
    x.run_up = run_up;
    x.off_part = true;
    x.run_out = 0.0;
    // The spot: on the line, or where the pose held to the part meets it (with the normal there).
    const Eigen::Isometry3d& pose = ext.poses[s];  // (held past the edge: moved as at the edge)
    x.point = w.point + (aimed_at(*line, pose) - line->spot);
    if (const std::optional<Spot> hit = part_under(*line, pose)) x.normal = hit->normal;
    x.uv = w.uv + d * line->uv_per_m;
    if (run_up && beyond >= 0) x.pass = waypoints[beyond].pass;  // connecting: the pass it moves on to
    ext.waypoints.push_back(x);
    if (s < ext.sprayed) ext.length = d;
  }
  // The move on to the path's next waypoint must not jump or be blocked: where it would, the gun goes back
  // along the extension (each step one it made outward) until it can move on, at worst to the end itself.
  if (next != nullptr && !r.moves_on && !ext.joints.empty()) {
    ext.back.push_back(static_cast<int>(ext.joints.size()) - 2);  // the tip itself cannot move on
    for (int i = static_cast<int>(ext.joints.size()) - 2; i >= 0 && !can_move_on(ext.joints[i], *next, max_joint_step, blocked);
         --i)
      ext.back.push_back(i - 1);
  }
  return ext;
}

// Solves the run-out [first, last] of pass end `end` (`outward` +1: after it, -1: before it) again from
// the path's configuration there: its spray-on part, then its run-up (Waypoint::run_up) as that part goes on;
// false, and the path unchanged, where a step of the spray-on part fails a check (a run-up that fails one
// keeps its configurations, which the spray-on part moves on to).
bool resolve(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
             PathResult& path, int end, int outward, int first, int last, double max_joint_step,
             const StepBlocked& blocked, const RunOutSurface& surface) {
  const std::optional<RunOutLine> line = line_of(waypoints, path, end, inner_of(waypoints, end, outward), surface);
  if (!line) return false;
  const int count = last - first + 1;
  int sprayed = 0;
  while (sprayed < count && !waypoints[end + (sprayed + 1) * outward].run_up) ++sprayed;
  if (sprayed == 0) return false;
  std::vector<double> distances;
  for (int k = 1; k <= count; ++k) distances.push_back((waypoints[end + k * outward].point - waypoints[end].point).norm());
  const auto joints_at = [&](int k) -> const Eigen::VectorXd* {  // k steps out from the end, null past the path
    const int i = end + k * outward;
    return i >= 0 && i < static_cast<int>(waypoints.size()) ? &path.joints[i] : nullptr;
  };
  const std::vector<double> spray_distances(distances.begin(), distances.begin() + sprayed);
  const RunOut r = best_run_out(robot, tool, *line, spray_distances, joints_at(sprayed + 1), max_joint_step, blocked, true);
  if (!r.stopped.empty() || !r.moves_on) return false;
  const auto store = [&](const RunOut& out, int from) {
    for (int k = from; k <= static_cast<int>(out.joints.size()); ++k) {
      path.joints[end + k * outward] = out.joints[k - 1];
      path.poses[end + k * outward] = out.poses[k - 1];
    }
  };
  store(r, 1);
  if (sprayed < count) {
    const RunOut u = solve_run_out(robot, tool, *line, distances, r.how, joints_at(count + 1), max_joint_step, blocked,
                                   static_cast<std::size_t>(count));
    if (u.stopped.empty() && u.moves_on) store(u, sprayed + 1);
  }
  return true;
}

// Is waypoint `end` one of a lone step's twins (pattern_detail::double_lone_steps): Stage C doubled the step, so
// that its two ends run out along its pass's line; the timer merges the twins into one knot, so it sprays only
// along those run-outs.
bool lone_twin(const std::vector<Waypoint>& waypoints, int end) {
  const auto twin = [&](int i) {
    return i >= 0 && i < static_cast<int>(waypoints.size()) && on_pass(waypoints[i]) &&
           waypoints[i].pass == waypoints[end].pass && (waypoints[i].point - waypoints[end].point).norm() < 1e-12;
  };
  return twin(end - 1) || twin(end + 1);
}

// `surface` with its limits raised to what pass end `end` itself leans from the normal and misses its standoff
// where its axis meets the part (Stage D holds a waypoint within alpha and the band, not within their halves):
// a run-out held so need not turn the tool upright in its first step.
RunOutSurface as_held_as(const RunOutSurface& surface, const std::vector<Waypoint>& waypoints, const PathResult& path,
                         int end) {
  RunOutSurface out = surface;
  if (!surface.spot) return out;
  const Eigen::Isometry3d& pose = path.poses[end];
  if (const std::optional<Spot> hit = surface.spot(pose)) {
    constexpr double kSlack = 1e-9;  // rad and m: the end's own pose passes its own test
    const double reach = (waypoints[end].point - pose.translation()).dot(pose.linear().col(2));
    out.max_tilt = std::max(out.max_tilt, spot_tilt(pose, *hit) + kSlack);
    out.max_offset_error = std::max(out.max_offset_error, std::abs(hit->distance - reach) + kSlack);
  }
  return out;
}

}  // namespace

OvershootResult add_overshoot(const RobotModel& robot, const Eigen::Isometry3d& tool, std::vector<Waypoint>& waypoints,
                              PathResult& path, double overshoot, double max_joint_step, const StepBlocked& blocked,
                              double speed, const RunOutSurface& surface) {
  const int m = static_cast<int>(waypoints.size());
  if (path.joints.size() != waypoints.size() || path.poses.size() != waypoints.size() ||
      path.psi.size() != waypoints.size())
    throw InvalidInputError("add_overshoot: the path has " + std::to_string(path.joints.size()) +
                            " configurations for " + std::to_string(m) + " waypoints");
  if (!(std::isfinite(overshoot) && overshoot >= 0))
    throw InvalidInputError("add_overshoot: overshoot must be >= 0 m, got " + std::to_string(overshoot));
  OvershootResult out;
  const auto needs_run_out = [&](const Waypoint& w) { return w.run_out > 0; };
  if (overshoot == 0 && std::none_of(waypoints.begin(), waypoints.end(), needs_run_out)) return out;
  // Each end runs out by the overshoot, or farther where Stage C asked for it (Waypoint::run_out).
  const auto length = [&](int end) { return std::max(overshoot, waypoints[end].run_out); };

  // Extensions before (lead-in) and after (run-out) each waypoint that starts or ends a pass.
  std::vector<Extension> before(m), after(m);
  std::ostringstream note;
  int listed = 0;
  auto record = [&](const Extension& e, int end, const char* which) {
    ++out.ends;
    out.added += static_cast<int>(e.joints.size() + e.back.size());
    if (!e.back.empty()) ++out.returned;
    if (e.stopped.empty()) return;
    ++out.shortened;
    if (listed++ < static_cast<int>(kListedEnds))
      note << "pass " << waypoints[end].pass << " " << which << ": overshoot " << e.length << " of " << e.requested
           << " m (" << e.stopped << "). ";
  };
  for (int s = 0; s < m;) {
    if (!on_pass(waypoints[s])) {
      ++s;
      continue;
    }
    int e = s;
    while (e + 1 < m && on_pass(waypoints[e + 1]) && waypoints[e + 1].pass == waypoints[s].pass) ++e;
    // Only where the spray stops: at the path's ends and next to a connecting move (a spiral's turns
    // run on into each other).
    const bool starts = e > s && (s == 0 || waypoints[s - 1].connecting) && length(s) > 0;
    const bool ends = e > s && (e + 1 == m || waypoints[e + 1].connecting) && length(e) > 0;
    const auto extend_both = [&](const RunOutSurface& held) {
      if (starts)
        before[s] = extend(robot, tool, waypoints, path, s, inner_of(waypoints, s, -1), s > 0 ? s - 1 : -1,
                           overshoot, max_joint_step, blocked, speed, held);
      if (ends)
        after[e] = extend(robot, tool, waypoints, path, e, inner_of(waypoints, e, 1), e + 1 < m ? e + 1 : -1,
                          overshoot, max_joint_step, blocked, speed, held);
    };
    extend_both(surface);
    // A lone step whose ends spray none of their run-outs paints nothing. Where it leans more than a run-out
    // may (Stage D holds it within alpha), the first step turned upright can be what no joint motion near it
    // reaches (a joint at its limit): its ends try again held no more upright than it is.
    if (e == s + 1 && lone_twin(waypoints, s) && before[s].sprayed == 0 && after[e].sprayed == 0)
      extend_both(as_held_as(surface, waypoints, path, s));
    if (starts) record(before[s], s, "start");
    if (ends) record(after[e], e, "end");
    s = e + 1;
  }
  if (out.added == 0 && out.shortened == 0) return out;

  // The way back along an extension: its own configurations (or the end's), spray off.
  const auto way_back = [&](const Extension& e, int end, int k, int pass) {
    Waypoint w = k >= 0 ? e.waypoints[k] : waypoints[end];
    w.connecting = true;
    w.run_up = false;
    w.pass = pass;
    w.run_out = 0.0;
    return std::make_tuple(w, k >= 0 ? e.poses[k] : path.poses[end], k >= 0 ? e.joints[k] : path.joints[end]);
  };

  std::vector<Waypoint> new_waypoints;
  PathResult new_path = path;
  new_path.poses.clear();
  new_path.joints.clear();
  new_path.psi.clear();
  std::vector<int> index(m);
  auto append = [&](const Waypoint& w, const Eigen::Isometry3d& pose, const Eigen::VectorXd& q, double psi) {
    new_waypoints.push_back(w);
    new_path.poses.push_back(pose);
    new_path.joints.push_back(q);
    new_path.psi.push_back(psi);
  };
  for (int i = 0; i < m; ++i) {
    const Extension& in = before[i];
    for (auto k = in.back.rbegin(); k != in.back.rend(); ++k) {  // out along the lead-in from the start, spray off
      const auto [w, pose, q] = way_back(in, i, *k, waypoints[i].pass);
      append(w, pose, q, path.psi[i]);
    }
    for (int k = static_cast<int>(in.joints.size()) - 1; k >= 0; --k)  // outward from the start: reversed
      append(in.waypoints[k], in.poses[k], in.joints[k], path.psi[i]);
    index[i] = static_cast<int>(new_waypoints.size());
    append(waypoints[i], path.poses[i], path.joints[i], path.psi[i]);
    const Extension& o = after[i];
    for (std::size_t k = 0; k < o.joints.size(); ++k) append(o.waypoints[k], o.poses[k], o.joints[k], path.psi[i]);
    for (int k : o.back) {  // back along the run-out toward the end, spray off, carrying the next pass's number
      const auto [w, pose, q] = way_back(o, i, k, i + 1 < m ? waypoints[i + 1].pass : waypoints[i].pass);
      append(w, pose, q, path.psi[i]);
    }
  }
  for (Singularity& s : new_path.singularities)
    if (s.waypoint >= 0 && s.waypoint < m) s.waypoint = index[s.waypoint];
  waypoints = std::move(new_waypoints);
  path = std::move(new_path);
  if (out.shortened > 0) {
    std::ostringstream head;
    head << out.shortened << " of " << out.ends << " pass ends have a shorter overshoot than asked: ";
    out.note = head.str() + note.str();
  }
  if (out.returned > 0)
    out.note += std::to_string(out.returned) + " pass ends go back along their overshoot, spray off, where the move "
                "on from its tip would jump a joint or come near a body. ";
  return out;
}

int resolve_run_outs(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                     PathResult& path, double max_joint_step, const StepBlocked& blocked, const std::vector<int>& keep,
                     const RunOutSurface& surface) {
  const int m = static_cast<int>(waypoints.size());
  if (path.joints.size() != waypoints.size() || path.poses.size() != waypoints.size() ||
      (!keep.empty() && keep.size() != waypoints.size()))
    throw InvalidInputError("resolve_run_outs: the path has " + std::to_string(path.joints.size()) +
                            " configurations and " + std::to_string(keep.size()) + " keep flags for " +
                            std::to_string(m) + " waypoints");
  const auto kept = [&](int a, int b) {
    return !keep.empty() && std::any_of(keep.begin() + a, keep.begin() + b + 1, [](int k) { return k != 0; });
  };
  int failed = 0;
  for (int first = 0; first < m;) {
    // A run-out with its run-up (a way back along a run-out is connecting: it keeps its configurations).
    const auto run_out = [&](int i) {
      return waypoints[i].off_part && (!waypoints[i].connecting || waypoints[i].run_up);
    };
    if (!run_out(first)) {
      ++first;
      continue;
    }
    int last = first;
    while (last + 1 < m && run_out(last + 1)) ++last;
    // A run-out follows its pass's last waypoint; a lead-in comes before its pass's first.
    const bool after = first > 0 && on_pass(waypoints[first - 1]);
    const int end = after ? first - 1 : last + 1;
    // A lone step's run-out was held no more upright than its end where add_overshoot found it so.
    const auto solved = [&](const RunOutSurface& held) {
      return resolve(robot, tool, waypoints, path, end, after ? 1 : -1, first, last, max_joint_step, blocked, held);
    };
    if (end < m && on_pass(waypoints[end]) && !kept(std::min(first, end), std::max(last, end)) && !solved(surface) &&
        !(lone_twin(waypoints, end) && solved(as_held_as(surface, waypoints, path, end))))
      ++failed;
    first = last + 1;
  }
  return failed;
}

}  // namespace freecover
