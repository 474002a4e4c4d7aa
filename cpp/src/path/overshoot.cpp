#include <freecover/error.hpp>
#include <freecover/path/overshoot.hpp>
#include <freecover/robot/ik.hpp>
#include "robot/limit_margin.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

namespace freecover {
namespace {

using detail::kPathLimitMargin;
constexpr int kTangentChord = 2;       // waypoints back from a pass end over which its tangent is taken
constexpr std::size_t kListedEnds = 5; // shortened ends named in the note

struct Extension {
  std::vector<Waypoint> waypoints;  // outward from the pass end
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::VectorXd> joints;
  std::string stopped;  // why it is shorter than requested, empty if it is not
  double requested = 0.0;  // m asked for
  double length = 0.0;     // m reached
  // The way back along the extension, spray off, where the move between its tip and the path's next
  // waypoint would jump or be blocked: indices into `waypoints` from the tip inward, -1 for the end itself.
  std::vector<int> back;
};

bool near_limit(const RobotModel& robot, const Eigen::VectorXd& q) {
  const JointLimits& lim = robot.limits();
  return ((q - lim.lower).array() < kPathLimitMargin).any() || ((lim.upper - q).array() < kPathLimitMargin).any();
}

double largest_step(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

// The run-out from waypoint `end` of a pass whose inner neighbour (kTangentChord back, or fewer) is `inner`,
// at least `min_length` m long (the overshoot) or as far as its Waypoint::run_out reaches in uv;
// `beyond` is the path's next waypoint past the end (-1 for none), which the path must move on to.
Extension extend(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                 const PathResult& path, int end, int inner, int beyond, double min_length, double max_joint_step,
                 const StepBlocked& blocked) {
  Extension ext;
  const Waypoint& w = waypoints[end];
  const Eigen::Vector3d n = w.normal.normalized();
  // Along the pass's own line where Stage C gave it, else along the waypoints' chord.
  const bool own_line = w.line_chord.norm() > 0;
  Eigen::Vector3d chord = own_line ? w.line_chord : Eigen::Vector3d(w.point - waypoints[inner].point);
  const Eigen::Vector2d uv_chord = own_line ? w.line_chord_uv : Eigen::Vector2d(w.uv - waypoints[inner].uv);
  const double chord_length = chord.norm();
  chord -= chord.dot(n) * n;
  if (chord.norm() < 1e-9 || chord_length < 1e-9) {
    ext.stopped = "no pass direction";
    return ext;
  }
  const Eigen::Vector3d along = chord.normalized();
  const Eigen::Vector2d uv_per_m = uv_chord / chord_length;
  // Waypoint::run_out is m in uv: the TCP travels what reaches that far in uv.
  const double overshoot =
      std::max(min_length, uv_per_m.norm() > 1e-9 ? w.run_out / uv_per_m.norm() : w.run_out);
  ext.requested = overshoot;
  const double last_step = (w.point - waypoints[end + (inner < end ? -1 : 1)].point).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(overshoot / std::max(last_step, 1e-3) - 1e-9)));
  IkOptions ik;
  ik.mode = IkMode::Full;
  ik.tool = tool;
  Eigen::VectorXd q = path.joints[end];
  for (int s = 1; s <= steps; ++s) {
    const double d = overshoot * s / steps;
    Eigen::Isometry3d pose = path.poses[end];
    pose.translation() += d * along;
    const IkResult r = solve_ik(robot, pose, q, ik);
    if (!r.success) ext.stopped = "IK: " + r.reason;
    else if (near_limit(robot, r.q)) ext.stopped = "a joint within 0.01 rad of its position limit";
    else if (largest_step(r.q, q) > max_joint_step) ext.stopped = "a joint jump";
    else if (blocked && blocked(q, r.q)) ext.stopped = "a collision";
    if (!ext.stopped.empty()) break;
    q = r.q;
    Waypoint x = w;
    x.cell = -1;
    x.face = -1;
    x.connecting = false;
    x.off_part = true;
    x.run_out = 0.0;
    x.point = w.point + d * along;
    x.uv = w.uv + d * uv_per_m;
    ext.waypoints.push_back(x);
    ext.poses.push_back(pose);
    ext.joints.push_back(q);
    ext.length = d;
  }
  // The move on to the path's next waypoint must not jump or be blocked: where it would, the gun goes back
  // along the extension (each step one it made outward) until it can move on, at worst to the end itself.
  const auto moves_on = [&](const Eigen::VectorXd& from) {
    return largest_step(from, path.joints[beyond]) <= max_joint_step && !(blocked && blocked(from, path.joints[beyond]));
  };
  if (beyond >= 0)
    for (int i = static_cast<int>(ext.joints.size()) - 1; i >= 0 && !moves_on(ext.joints[i]); --i) ext.back.push_back(i - 1);
  return ext;
}

bool on_pass(const Waypoint& w) { return !w.connecting && !w.off_part; }

}  // namespace

OvershootResult add_overshoot(const RobotModel& robot, const Eigen::Isometry3d& tool, std::vector<Waypoint>& waypoints,
                              PathResult& path, double overshoot, double max_joint_step, const StepBlocked& blocked) {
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
    if (e > s && (s == 0 || waypoints[s - 1].connecting) && length(s) > 0) {
      before[s] = extend(robot, tool, waypoints, path, s, std::min(e, s + kTangentChord), s > 0 ? s - 1 : -1,
                         overshoot, max_joint_step, blocked);
      record(before[s], s, "start");
    }
    if (e > s && (e + 1 == m || waypoints[e + 1].connecting) && length(e) > 0) {
      after[e] = extend(robot, tool, waypoints, path, e, std::max(s, e - kTangentChord), e + 1 < m ? e + 1 : -1,
                        overshoot, max_joint_step, blocked);
      record(after[e], e, "end");
    }
    s = e + 1;
  }
  if (out.added == 0 && out.shortened == 0) return out;

  // The way back along an extension: its own configurations (or the end's), spray off.
  const auto way_back = [&](const Extension& e, int end, int k, int pass) {
    Waypoint w = k >= 0 ? e.waypoints[k] : waypoints[end];
    w.connecting = true;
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

}  // namespace freecover
