#include "freecover/planner.hpp"

#include "freecover/geometry/mesh_index.hpp"
#include "freecover/robot/ik.hpp"
#include "path/node_smoothing.hpp"
#include "geometry/angle.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <optional>
#include <sstream>

namespace freecover {

namespace {

using detail::kPi;
constexpr int kSmoothingRetries = 4;  // rounds that hold more of Stage B's nodes where the smoothed curve fails

std::string field_problem(const std::string& field, const std::string& rule, double value) {
  std::ostringstream out;
  out << field << " must be " << rule << ", got " << value;
  return out.str();
}

void require_positive(std::vector<std::string>& problems, const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0)) problems.push_back(field_problem(field, "> 0", value));
}

bool is_rigid(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  return t.matrix().allFinite() && (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         r.determinant() > 0;
}

/// Vertices mapped by a rigid transform.
Vertices transformed(const Vertices& vertices, const Eigen::Isometry3d& pose) {
  Vertices out(vertices.rows(), 3);
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    out.row(i) = (pose * Eigen::Vector3d(vertices.row(i).transpose())).transpose();
  return out;
}

/// +1 when the winding normals face `viewpoint` (area-weighted over the faces), else -1.
int normal_sign_facing(const MeshIndex& mesh, const Eigen::Vector3d& viewpoint) {
  const Vertices& v = mesh.vertices();
  const Faces& f = mesh.faces();
  double score = 0.0;
  for (int i = 0; i < mesh.num_faces(); ++i) {
    const Eigen::Vector3d centroid = (v.row(f(i, 0)) + v.row(f(i, 1)) + v.row(f(i, 2))).transpose() / 3.0;
    const double area = face_area(v, f, i);
    score += area * mesh.face_normal(i).dot((viewpoint - centroid).normalized());
  }
  return score >= 0.0 ? +1 : -1;
}

/// Auto: the side facing the robot, seen from the TCP of the start configuration (the robot's
/// base sits below most parts, so "facing the base" would pick the underside of a part on a table).
int resolve_normal_sign(const PlannerConfig& c, const MeshIndex& mesh) {
  switch (c.tool_side) {
    case ToolSide::Normals: return +1;
    case ToolSide::Flip: return -1;
    case ToolSide::Auto: break;
  }
  return normal_sign_facing(mesh, (c.robot.fk(c.start) * c.tool).translation());
}

/// Adds each stage's wall time into PlanResult::timings_s (a stage timed in several rounds, as the
/// timing and the collision check of each smoothing round, gets their sum).
class StageClock {
 public:
  explicit StageClock(PlanResult& result) : result_(result) {}
  void start() { t0_ = std::chrono::steady_clock::now(); }
  void stop(const std::string& stage) {
    result_.timings_s[stage] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  PlanResult& result_;
  std::chrono::steady_clock::time_point t0_;
};

bool cancelled(const std::atomic<bool>* cancel, PlanResult& result) {
  if (cancel == nullptr || !cancel->load()) return false;
  result.feasible = false;
  result.reason = "cancelled";
  return true;
}

void fail(PlanResult& result, const std::string& stage, const std::string& reason) {
  result.feasible = false;
  result.failed_stage = stage;
  result.reason = reason;
}

/// Stage D from the configuration the search reached in the first waypoint's cell (the ones it
/// reached in the other cells are plan_path's fallback seeds). Where smoothing cannot remove a
/// singularity, the path is planned again from the job's start configuration (the search's
/// configurations can wander far along the arm's self-motion), then backwards from the last
/// waypoint: a raster or spiral covers the same cells in either direction. A backwards success
/// reverses `waypoints`; when every attempt fails, the first one's result says why.
PathResult plan_coverage_path(const PlannerConfig& c, const PathOptions& options,
                              const std::vector<Eigen::VectorXd>& cell_q, std::vector<Waypoint>& waypoints) {
  const auto reached_or_start = [&](const Waypoint& w) -> const Eigen::VectorXd& {
    const Eigen::VectorXd& q = cell_q[w.cell];
    return q.size() == c.robot.dof() ? q : c.start;
  };
  const Eigen::VectorXd& forward_start = reached_or_start(waypoints.front());
  PathResult first = plan_path(c.robot, waypoints, forward_start, options, cell_q);
  if (first.feasible) return first;
  std::vector<Waypoint> reversed(waypoints.rbegin(), waypoints.rend());
  const Eigen::VectorXd& backward_start = reached_or_start(reversed.front());
  using Attempt = std::pair<const std::vector<Waypoint>*, const Eigen::VectorXd*>;
  std::vector<Attempt> retries;
  if (forward_start != c.start) retries.push_back({&waypoints, &c.start});  // else: tried above
  retries.push_back({&reversed, &backward_start});
  if (backward_start != c.start) retries.push_back({&reversed, &c.start});
  for (const auto& [path, start] : retries) {
    PathResult retry = plan_path(c.robot, *path, *start, options, cell_q);
    if (!retry.feasible) continue;
    if (path == &reversed) waypoints = std::move(reversed);
    return retry;
  }
  return first;
}

/// Each waypoint moved to where its cell's node aims: the surface point its tool axis meets (inside the
/// cell; off the centre where only that point was reachable) and the surface normal there, the one
/// alpha is measured against. A pass end's run-out is lengthened (or shortened) by how far the aim moved
/// the end back (or on) along the pass's line, so that it ends (and its spray stops) where Stage C's coverage counted it.
void aim_at_nodes(const TaskConstraintEvaluator& constraints, const std::vector<Eigen::VectorXd>& cell_q,
                  std::vector<Waypoint>& waypoints) {
  for (Waypoint& w : waypoints) {
    if (w.cell < 0 || w.cell >= static_cast<int>(cell_q.size()) || cell_q[w.cell].size() == 0) continue;
    const ConstraintCheck check = constraints.check(cell_q[w.cell]);
    if (!check.ok()) continue;
    if (w.line_chord_uv.norm() > 0) {  // a pass end: its run-out still ends where Stage C counted it along the line
      const double moved_back = (w.uv - check.uv).dot(w.line_chord_uv.normalized());
      w.run_out = std::max(0.0, w.run_out + moved_back);
      w.spray_out = std::max(0.0, w.spray_out + moved_back);  // and its spray stops there too
    }
    w.point = check.hit.point;
    w.normal = constraints.normal_sign() * constraints.mesh().surface_normal(check.hit.face, check.hit.barycentric);
    w.face = check.hit.face;
    w.uv = check.uv;
  }
}

// Stage D's joints smoothed (path/node_smoothing.hpp): an on-part waypoint's tool axis may turn by half
// what alpha leaves it (the other half is for the curve between the nodes); the run-outs are then solved
// again from their smoothed pass ends (resolve_run_outs: so the joint path goes on across the edge, held to
// `surface` where it paints the part). The waypoints with `held[i]` nonzero keep Stage B's nodes (a held
// run-out, add_overshoot's).
PathResult smoothed_path(const PlannerConfig& c, const std::vector<Waypoint>& waypoints, const PathResult& path,
                         const std::vector<int>& held, const StepBlocked& blocked, const RunOutSurface& surface) {
  std::vector<double> tilt;
  std::vector<int> fixed = held;
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const bool free = !waypoints[i].off_part && i < path.psi.size() && std::isfinite(path.psi[i]);
    tilt.push_back(free ? std::max(0.0, 0.5 * (c.task.max_angle - path.psi[i])) : 0.0);
    if (waypoints[i].off_part) fixed[i] = 1;
  }
  detail::NodeSmoothing options;
  options.offset = c.task.offset;
  options.tool = c.tool;
  options.max_joint_step = c.path.max_joint_step;
  PathResult out = path;
  out.joints = detail::smooth_nodes(c.robot, path.joints, tilt, fixed, options);
  for (size_t i = 0; i < out.joints.size(); ++i) out.poses[i] = c.robot.fk(out.joints[i]) * c.tool;
  resolve_run_outs(c.robot, c.tool, waypoints, out, c.path.max_joint_step, blocked, held, surface);
  for (size_t i = 0; i < out.joints.size(); ++i)
    out.psi[i] = detail::angle_between(out.poses[i].linear().col(2), -waypoints[i].normal.normalized());
  out.smoothing_held = static_cast<int>(std::count(held.begin(), held.end(), 1));
  return out;
}

/// Holds at Stage B's nodes the waypoints that shape the timed curve at each of `times` (s): the curve
/// between waypoints i and i + 1 blends nodes i - 1 to i + 2; `reach` more on each side. False when
/// all of those were held already.
bool hold_nodes(const std::vector<double>& waypoint_time, const std::vector<double>& times, int reach,
                std::vector<int>& held) {
  bool more = false;
  const int n = static_cast<int>(held.size());
  for (double t : times) {
    const int before = waypoint_at(waypoint_time, t);
    for (int i = std::max(0, before - 1 - reach); i <= std::min(n - 1, before + 2 + reach); ++i) {
      more = more || !held[static_cast<size_t>(i)];
      held[static_cast<size_t>(i)] = 1;
    }
  }
  return more;
}

/// The times (s) of the samples outside a position limit.
std::vector<double> samples_past_limits(const RobotModel& robot, const Trajectory& trajectory) {
  const JointLimits& limits = robot.limits();
  std::vector<double> out;
  for (Eigen::Index i = 0; i < trajectory.q.rows(); ++i) {
    const Eigen::VectorXd q = trajectory.q.row(i).transpose();
    if ((q - limits.lower).minCoeff() < 0 || (limits.upper - q).minCoeff() < 0)
      out.push_back(trajectory.time[static_cast<size_t>(i)]);
  }
  return out;
}

/// "the timed trajectory passes J's lower limit by X rad at t = T s (sample S)": the sample and
/// joint of the deepest position-limit violation (the trajectory has one).
std::string position_limit_message(const RobotModel& robot, const Trajectory& trajectory) {
  const JointLimits& limits = robot.limits();
  double worst = 0;
  Eigen::Index sample = 0, joint = 0;
  bool lower = true;
  for (Eigen::Index i = 0; i < trajectory.q.rows(); ++i)
    for (Eigen::Index j = 0; j < trajectory.q.cols(); ++j) {
      const double below = limits.lower[j] - trajectory.q(i, j), above = trajectory.q(i, j) - limits.upper[j];
      if (std::max(below, above) > worst) {
        worst = std::max(below, above);
        sample = i;
        joint = j;
        lower = below > above;
      }
    }
  std::ostringstream out;
  out << "the timed trajectory passes " << robot.joint_names()[static_cast<size_t>(joint)] << "'s "
      << (lower ? "lower" : "upper") << " limit by " << std::fixed << std::setprecision(4) << worst << " rad at t = "
      << std::setprecision(2) << trajectory.time[static_cast<size_t>(sample)] << " s (sample " << sample << ")";
  return out.str();
}

/// "N cells lie farther than R m from every spray pass<context>: (j, k) at (x, y, z) m, ..." (the first few).
std::string uncovered_reason(const PatternResult& pattern, const UvGrid& grid, const std::string& context = "") {
  constexpr std::size_t kListed = 5;
  std::ostringstream out;
  out.precision(3);
  out << pattern.uncovered_cells.size() << " cells lie farther than " << pattern.coverage_radius
      << " m (omega/2 + half a cell diagonal) from every spray pass" << context << ":";
  for (std::size_t i = 0; i < std::min(kListed, pattern.uncovered_cells.size()); ++i) {
    const UvCell& cell = grid.cell(pattern.uncovered_cells[i]);
    out << (i ? "; " : " ") << "(j, k) = (" << cell.j << ", " << cell.k << ") at (" << cell.point.x() << ", "
        << cell.point.y() << ", " << cell.point.z() << ") m";
  }
  if (pattern.uncovered_cells.size() > kListed) out << "; ...";
  out << " (set task.allow_uncovered: true to plan anyway)";
  return out.str();
}

/// Fails `result` at the pattern stage for the uncovered cells (uncovered_reason) and names them in
/// infeasible_regions as one region of kind not_connected: Stage B connected them, but no sprayed motion
/// of the path passes within the coverage radius (a pass end whose run-outs were cut).
void fail_uncovered(PlanResult& result, const UvGrid& grid, const std::string& context = "") {
  const PatternResult& pattern = result.pattern;
  fail(result, "pattern", uncovered_reason(pattern, grid, context));
  UnreachableRegion region;
  region.status = CellStatus::Connected;
  region.cells = pattern.uncovered_cells;
  region.kind = "not_connected";
  // The cells' extents (centre +- half a cell), as Stage B's regions give theirs.
  const Eigen::Vector2d half(0.5 * grid.du(), 0.5 * grid.dv());
  region.uv_min = region.uv_max = grid.cell(region.cells.front()).uv;
  for (int i : region.cells) {
    region.uv_min = region.uv_min.cwiseMin(grid.cell(i).uv - half);
    region.uv_max = region.uv_max.cwiseMax(grid.cell(i).uv + half);
  }
  region.reason = result.reason;
  region.evidence = {{"uncovered_cells", static_cast<double>(region.cells.size())},
                     {"coverage_radius_m", pattern.coverage_radius}};
  region.blocking = "no sprayed motion passes within the coverage radius";
  result.feasibility.regions.push_back(std::move(region));
}

/// The coat is laid by the timed spray spot, not the waypoints: adds to the uncovered cells those farther
/// than the coverage radius from its path while it sprays (cells_missed_by_spot); false (and `result` failed,
/// saying where) when any is left and the job does not allow it.
bool judge_spot_coverage(const PlannerConfig& c, const UvGrid& grid, PlanResult& result) {
  PatternResult& pattern = result.pattern;
  const Eigen::MatrixXd spot = spray_spot_path(c.robot, c.tool, result.trajectory, c.task.offset);
  std::vector<int> missed = cells_missed_by_spot(result.cells, spot, result.trajectory.spray, pattern.coverage_radius);
  std::vector<int> both;
  std::set_union(pattern.uncovered_cells.begin(), pattern.uncovered_cells.end(), missed.begin(), missed.end(),
                 std::back_inserter(both));
  pattern.uncovered_cells = std::move(both);
  pattern.uncovered = static_cast<int>(pattern.uncovered_cells.size());
  if (pattern.uncovered == 0 || c.allow_uncovered) return true;
  fail_uncovered(result, grid, " along the timed spray spot's path");
  return false;
}

/// Does the timed motion from sample k to k + 1 come nearer a body than its threshold? The chord between
/// them, plus the spline's bow off it (dt^2 / 8 * |ddq| at the ends), checked by CollisionWorld::check_segment.
/// The verdict on each step of the samples last seen is kept: asked again with the same samples (the planner's
/// check of the trajectory the timer's last round went through), a step is not searched again.
class SampleSteps {
 public:
  explicit SampleSteps(const CollisionWorld& world) : world_(world) {}

  CollisionCheck operator()(const Trajectory& t, Eigen::Index k) {
    if (k + 1 >= t.q.rows()) return world_.check(t.q.row(k).transpose());
    const double dt = t.time[static_cast<std::size_t>(k + 1)] - t.time[static_cast<std::size_t>(k)];
    const Eigen::Index n = t.q.cols();
    Eigen::VectorXd step(3 * n);  // a, b and the bow
    step << t.q.row(k).transpose(), t.q.row(k + 1).transpose(),
        (dt * dt / 8.0) * t.ddq.row(k).cwiseAbs().cwiseMax(t.ddq.row(k + 1).cwiseAbs()).transpose();
    const std::size_t at = static_cast<std::size_t>(k);
    if (at < seen_.size() && seen_[at].first.size() == step.size() && seen_[at].first == step) return seen_[at].second;
    const CollisionCheck c = world_.check_segment(step.head(n), step.segment(n, n), step.tail(n));
    if (seen_.size() <= at) seen_.resize(at + 1);
    seen_[at] = {std::move(step), c};
    return c;
  }

 private:
  const CollisionWorld& world_;
  std::vector<std::pair<Eigen::VectorXd, CollisionCheck>> seen_;  // per step k: its a, b, bow and the verdict
};

/// The first timed sample whose motion to the next one comes nearer a body than its threshold.
CollisionHit first_collision(SampleSteps& steps, const Trajectory& t) {
  CollisionHit hit;
  const Eigen::Index count = t.q.rows() == 1 ? 1 : t.q.rows() - 1;  // one sample: a trajectory at rest
  for (Eigen::Index k = 0; k < count; ++k) {
    const CollisionCheck c = steps(t, k);
    if (!c.colliding) continue;
    hit.sample = static_cast<int>(k);
    hit.time = t.time[static_cast<std::size_t>(k)];
    hit.waypoint = waypoint_at(t.waypoint_time, hit.time);
    hit.check = c;
    return hit;
  }
  return hit;
}

/// What collides where Stage B failed: at the start cell when it got no configuration, then at the first
/// cell of each region cut off by collisions. The arm's pose there: IK for the tool on the cell's normal
/// at the standoff, seeded from the start, checked with Stage B's margins.
CollisionHit blocked_region(const PlannerConfig& c, const CollisionWorld& world, const PlanResult& r) {
  const FeasibilityResult& f = r.feasibility;
  std::vector<int> cells;
  if (f.start_cell >= 0 && f.status[static_cast<std::size_t>(f.start_cell)] == CellStatus::NoIk) cells.push_back(f.start_cell);
  for (const UnreachableRegion& region : f.regions)
    if (region.cause == ConstraintViolation::Collision && !region.cells.empty()) cells.push_back(region.cells.front());
  CollisionHit hit;
  for (const int index : cells) {
    const UvCell& cell = r.cells[static_cast<std::size_t>(index)];
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d z = -cell.normal;
    const Eigen::Vector3d x = z.unitOrthogonal();
    target.linear() << x, z.cross(x), z;
    target.translation() = cell.point + c.task.offset * cell.normal;
    IkOptions options;
    options.mode = IkMode::FreeToolZ;
    options.tool = c.tool;
    const Eigen::VectorXd step = Eigen::VectorXd::Constant(c.robot.dof(), c.feasibility.step);
    const CollisionCheck check = world.check_motion(solve_ik(c.robot, target, c.start, options).q, step);
    if (!check.colliding) continue;
    hit.cell = index;
    hit.check = check;
    return hit;
  }
  return hit;
}

std::string describe(const CollisionHit& hit) {
  std::ostringstream out;
  out.precision(4);
  const CollisionCheck& c = hit.check;
  if (hit.sample >= 0)
    out << "collision: " << c.body_a << " and " << c.body_b << " at waypoint " << hit.waypoint << " (t = " << hit.time
        << " s): ";
  else
    out << "collision: " << c.body_a << " and " << c.body_b << " at cell " << hit.cell << ": ";
  if (c.distance < 0) out << "they overlap by " << -c.distance * 1000 << " mm";
  else out << "they come within " << c.distance * 1000 << " mm, less than the " << c.threshold * 1000 << " mm required";
  return out.str();
}

/// Thickness at the grid's cell centres, and which of them lie inside the band along the boundary
/// (into result.coat.cell_counted).
Eigen::VectorXd cell_coat(const MeshIndex& mesh, const PlannerConfig& c, PlanResult& result) {
  const auto n = static_cast<Eigen::Index>(result.cells.size());
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points(n, 3), normals(n, 3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    points.row(i) = result.cells[i].point.transpose();
    normals.row(i) = result.cells[i].normal.transpose();
    uv.row(i) = result.cells[i].uv.transpose();
  }
  result.coat.cell_counted = vertices_inside_band(uv, result.uv_boundary, c.spray.width / 2);
  return CoatSimulator(mesh, points, normals, c.spray, c.task.offset)
      .simulate(c.robot, c.tool, result.trajectory, result.trajectory.spray);
}

}  // namespace

ToolSide tool_side_from_string(const std::string& name) {
  if (name == "auto") return ToolSide::Auto;
  if (name == "normals") return ToolSide::Normals;
  if (name == "flip") return ToolSide::Flip;
  throw InvalidInputError("tool_side must be one of auto, normals, flip; got '" + name + "'");
}

const char* to_string(ToolSide side) {
  switch (side) {
    case ToolSide::Auto: return "auto";
    case ToolSide::Normals: return "normals";
    case ToolSide::Flip: return "flip";
  }
  return "auto";
}

std::vector<std::string> PlannerConfig::validate() const {
  std::vector<std::string> problems;
  const int n = robot.dof();
  if (start.size() != n) {
    problems.push_back("start must have " + std::to_string(n) + " joint values (robot " + robot.name() + "), got " +
                       std::to_string(start.size()));
  } else if (!start.allFinite()) {
    problems.push_back("start has non-finite joint values");
  } else {
    const JointLimits& lim = robot.limits();
    for (int i = 0; i < n; ++i)
      if (start[i] < lim.lower[i] || start[i] > lim.upper[i]) {
        std::ostringstream out;
        out << "start[" << i << "] (" << robot.joint_names()[i] << ") = " << start[i] << " rad is outside its limits ["
            << lim.lower[i] << ", " << lim.upper[i] << "]";
        problems.push_back(out.str());
      }
  }
  if (!is_rigid(tool)) problems.push_back("tool must be a rigid transform");
  if (!is_rigid(mesh_pose)) problems.push_back("mesh_pose must be a rigid transform");
  if (!is_rigid(surface_frame)) problems.push_back("surface_frame must be a rigid transform");
  require_positive(problems, "task.offset", task.offset);
  if (!(std::isfinite(task.max_angle) && task.max_angle > 0 && task.max_angle < kPi / 2))
    problems.push_back(field_problem("task.max_angle", "in (0, pi/2) rad", task.max_angle));
  if (!(std::isfinite(task.offset_tolerance) && task.offset_tolerance >= 0))
    problems.push_back(field_problem("task.offset_tolerance", ">= 0 (0 = derived from the joint step)",
                                     task.offset_tolerance));
  require_positive(problems, "du", du);
  require_positive(problems, "dv", dv);
  require_positive(problems, "pattern.spacing", pattern.spacing);
  if (std::isfinite(pattern.spacing) && std::isfinite(du) && std::isfinite(dv) && pattern.spacing > 0 &&
      pattern.spacing < std::min(du, dv))
    problems.push_back(field_problem("pattern.spacing", ">= the cell size min(du, dv)", pattern.spacing));
  if (pattern.direction && !std::isfinite(*pattern.direction))
    problems.push_back("pattern.direction must be finite (or unset for auto)");
  require_positive(problems, "pattern.direction_step", pattern.direction_step);
  require_positive(problems, "speed", speed);
  require_positive(problems, "feasibility.step", feasibility.step);
  if (feasibility.max_jcells_per_pair <= 0)
    problems.push_back(field_problem("feasibility.max_jcells_per_pair", "> 0",
                                     static_cast<double>(feasibility.max_jcells_per_pair)));
  if (!(path.epsilon > 0 && path.epsilon <= 1)) problems.push_back(field_problem("path.epsilon", "in (0, 1]", path.epsilon));
  if (!(std::isfinite(path.max_joint_step) && path.max_joint_step > 0))
    problems.push_back(field_problem("path.max_joint_step", "> 0 rad", path.max_joint_step));
  if (path.smoothing_window < 1)
    problems.push_back(field_problem("path.smoothing_window", ">= 1", path.smoothing_window));
  if (path.max_smoothing_rounds < 0)
    problems.push_back(field_problem("path.max_smoothing_rounds", ">= 0", path.max_smoothing_rounds));
  require_positive(problems, "timing.sample_period", timing.sample_period);
  if (!(std::isfinite(collision.clearance) && collision.clearance >= 0))
    problems.push_back(field_problem("collision.clearance", ">= 0 m", collision.clearance));
  if (!(std::isfinite(collision.margin) && collision.margin >= 0))
    problems.push_back(field_problem("collision.margin", ">= 0 m (added to the motion margins)", collision.margin));
  for (const std::string& p : spray.validate()) problems.push_back(p);
  return problems;
}

Planner::Planner(PlannerConfig config) : config_(std::move(config)) {
  const std::vector<std::string> problems = config_.validate();
  if (problems.empty()) return;
  std::string message = "invalid planner config: ";
  for (size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : "") + problems[i];
  throw InvalidInputError(message);
}

PlanResult Planner::plan(const Vertices& vertices, const Faces& faces, const ProgressCallback& progress,
                         const std::atomic<bool>* cancel) const {
  const PlannerConfig& c = config_;
  PlanResult result;
  StageClock clock(result);
  auto report = [&](const std::string& stage, double fraction) {
    if (progress) progress(stage, fraction);
  };

  // Stage A: everything below works in the world (robot base) frame.
  clock.start();
  report("uv_grid", 0.0);
  validate_mesh(vertices, faces);
  const MeshIndex mesh(transformed(vertices, c.mesh_pose), faces);
  const Eigen::Isometry3d frame_world = c.mesh_pose * c.surface_frame;
  result.uv_map = build_uv_map(mesh, c.surface_type, frame_world);
  result.normal_sign = resolve_normal_sign(c, mesh);
  const UvGrid grid(mesh, result.uv_map, c.du, c.dv, result.normal_sign);
  result.cells = grid.cells();
  result.uv_boundary = grid.boundary();
  result.du = c.du;
  result.dv = c.dv;
  clock.stop("uv_grid");
  report("uv_grid", 1.0);
  if (cancelled(cancel, result)) return result;

  // Stage B.
  clock.start();
  TaskConstraintEvaluator constraints(c.robot, c.tool, mesh, grid, result.normal_sign, c.task, c.feasibility.step);
  std::optional<CollisionWorld> world;
  Eigen::VectorXd curve;  // rad per joint: how far off Stage B's lines the timed check looks
  if (c.collision.enabled) {
    world.emplace(c.robot, mesh.vertices(), mesh.faces(), c.collision);
    curve = narrowed_curve_deviation(c.robot, c.timing, c.path.max_joint_step);
    result.collision_margin =
        world->stride_margin(c.feasibility.step + 2 * curve.maxCoeff()) + CollisionWorld::segment_resolution();
    constraints.set_collision_world(&*world, curve);
  }
  FeasibilityOptions feasibility = c.feasibility;
  feasibility.max_joint_step = c.path.max_joint_step;
  const FeasibilityChecker checker(constraints, c.robot, feasibility);
  result.feasibility = checker.run(c.start, -1, false, progress, cancel);
  clock.stop("feasibility");
  if (cancelled(cancel, result)) return result;
  if (!result.feasibility.feasible) {
    fail(result, "feasibility", result.feasibility.reason);
    if (world) result.collision = blocked_region(c, *world, result);
    if (result.collision.cell >= 0) result.reason += "; " + describe(result.collision);
    return result;
  }

  // Stage C.
  clock.start();
  report("pattern", 0.0);
  PatternOptions pattern_options = c.pattern;
  pattern_options.run_out = c.spray.resolved_overshoot();
  result.pattern = PatternPlanner(grid, result.feasibility.edges, pattern_options).plan();
  clock.stop("pattern");
  report("pattern", 1.0);
  if (!result.pattern.ok) {
    fail(result, "pattern", result.pattern.reason);
    return result;
  }
  if (!result.pattern.uncovered_cells.empty() && !c.allow_uncovered) {
    fail_uncovered(result, grid);
    return result;
  }
  if (cancelled(cancel, result)) return result;

  // Stage D.
  clock.start();
  report("path", 0.0);
  PathOptions path_options = c.path;
  path_options.offset = c.task.offset;
  path_options.max_angle = c.task.max_angle;
  path_options.tool = c.tool;
  // G's edges compose in the Continuation variant: Stage D is the walk on G the pattern takes. The
  // lattice variants and a tool that must keep its roll along the travel run Algorithm 3 instead.
  if (c.feasibility.variant == SearchVariant::Continuation && c.path.roll == ToolRoll::MinimalChange) {
    aim_at_nodes(constraints, result.feasibility.cell_q, result.pattern.waypoints);
    result.path = follow_graph(c.robot, result.pattern.waypoints, result.feasibility.cell_q, path_options);
  } else
    result.path = plan_coverage_path(c, path_options, result.feasibility.cell_q, result.pattern.waypoints);
  clock.stop("path");
  report("path", 1.0);
  if (!result.path.feasible) {
    fail(result, "path", result.path.reason);
    return result;
  }
  // A run-out is held to Stage B's check (Stage B never saw it): does a joint move come too near a body?
  StepBlocked blocked;
  if (world)
    blocked = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
      return world->check_segment(a, b, curve, CollisionWorld::segment_resolution()).colliding;
    };
  // The spot is looked for up to twice the standoff, so a sample off the band is measured, not missed.
  const SpotFunction spot = mesh_spot(mesh, result.normal_sign, 2 * c.task.offset + constraints.offset_tolerance());
  // A run-out over the part paints it: it leans at most half alpha there and keeps within half the standoff
  // band (the other halves are for the curve between its waypoints, as the node smoothing leaves alpha).
  const RunOutSurface surface{spot, 0.5 * c.task.max_angle, 0.5 * constraints.offset_tolerance()};
  {  // passes run past the part's edge, so the gun is at speed before it reaches the part
    const OvershootResult overshoot =
        add_overshoot(c.robot, c.tool, result.pattern.waypoints, result.path, c.spray.resolved_overshoot(),
                      c.path.max_joint_step, blocked, c.speed, surface);
    result.pattern.note += overshoot.note;
    // Stage C counted on cell centres and whole run-outs: judge the waypoints as Stage D aimed and extended them.
    result.pattern.uncovered_cells = uncovered_cells(grid, result.pattern.waypoints, result.pattern.coverage_radius);
    result.pattern.uncovered = static_cast<int>(result.pattern.uncovered_cells.size());
    if (result.pattern.uncovered > 0 && !c.allow_uncovered) {
      fail_uncovered(result, grid,
                     overshoot.shortened > 0 ? " once the overshoot was shortened" : " as Stage D aims the waypoints");
      return result;
    }
  }
  if (cancelled(cancel, result)) return result;

  report("timing", 0.0);
  TimingOptions timing = c.timing;
  timing.speed = c.speed;
  timing.tool = c.tool;
  timing.offset = c.task.offset;
  timing.max_angle = c.task.max_angle;
  timing.offset_tolerance = constraints.offset_tolerance();
  std::optional<SampleSteps> steps;
  if (world) {  // a blend that swings into a body is narrowed toward the lines Stage B checked
    steps.emplace(*world);
    timing.collides = [&](const Trajectory& t, std::size_t k) { return (*steps)(t, static_cast<Eigen::Index>(k)).colliding; };
  }
  std::vector<int> spray;
  for (const Waypoint& w : result.pattern.waypoints) spray.push_back(w.connecting ? 0 : 1);
  // Times `path` and checks the samples; false (and `result` failed, saying why) where one breaks a limit,
  // alpha, the standoff or the clearance, with the times (s) of the samples that do in `where` (empty
  // for a fault of the whole profile).
  auto time_and_check = [&](const PathResult& path, std::vector<double>& where) {
    where.clear();
    clock.start();
    result.trajectory = time_trajectory(c.robot, path.joints, spray, timing, spot);
    result.metrics = compute_metrics(c.robot, c.tool, result.pattern.waypoints, path, result.trajectory);
    clock.stop("timing");
    // The path keeps its waypoints inside the position limits and within alpha and the standoff; the
    // curve between them must too (a Stage D failure: the timed trajectory is the path's output).
    if (!result.trajectory.fault.empty()) {
      fail(result, "path", "timed trajectory: " + result.trajectory.fault);
      return false;
    }
    if (result.metrics.min_joint_limit_margin < 0) {
      fail(result, "path", position_limit_message(c.robot, result.trajectory));
      where = samples_past_limits(c.robot, result.trajectory);
      return false;
    }
    const std::vector<size_t> bad =
        violating_samples(result.trajectory, c.task.offset, timing.offset_tolerance, timing.max_angle);
    if (!bad.empty()) {
      fail(result, "path", "timed trajectory: " + describe_violations(result.trajectory, bad, c.task.offset,
                                                                      timing.offset_tolerance, timing.max_angle));
      for (size_t k : bad) where.push_back(result.trajectory.time[k]);
      return false;
    }
    if (world) {
      clock.start();
      result.collision = first_collision(*steps, result.trajectory);
      clock.stop("collision");
      if (result.collision.sample >= 0) {
        fail(result, "collision", describe(result.collision));
        const size_t next = std::min(static_cast<size_t>(result.collision.sample) + 1, result.trajectory.time.size() - 1);
        where = {result.collision.time, result.trajectory.time[next]};
        return false;
      }
    }
    return true;
  };
  // The smoothed nodes first. Where their curve breaks a check, the nodes that shape it there keep
  // Stage B's and the rest is smoothed again, reaching a node further each round; after
  // kSmoothingRetries rounds (or a fault of the whole profile) Stage B's own nodes are timed (the lines
  // Stage B checked), so Stage B feasible still means planned.
  std::vector<int> held(result.pattern.waypoints.size(), 0);
  std::vector<double> where;
  for (int round = 0;; ++round) {
    PathResult smooth = smoothed_path(c, result.pattern.waypoints, result.path, held, blocked, surface);
    if (time_and_check(smooth, where)) {
      result.path = std::move(smooth);
      break;
    }
    if (round == kSmoothingRetries || !hold_nodes(result.trajectory.waypoint_time, where, round, held)) {
      result.path.smoothing_refused = result.failed_stage + ": " + result.reason;
      result.failed_stage.clear();  // not failed yet: the unsmoothed path decides
      result.reason.clear();
      result.collision = {};
      if (!time_and_check(result.path, where)) return result;
      break;
    }
    result.failed_stage.clear();
    result.reason.clear();
    result.collision = {};
  }
  report("timing", 1.0);
  if (!judge_spot_coverage(c, grid, result)) return result;

  clock.start();
  report("coat", 0.0);
  const CoatSimulator coat(mesh, result.normal_sign, c.spray, c.task.offset);
  result.coat.thickness = coat.simulate(c.robot, c.tool, result.trajectory, result.trajectory.spray);  // off on connecting moves
  result.coat.counted = vertices_inside_band(result.uv_map.vertex_uv, result.uv_boundary, c.spray.width / 2);
  result.coat.cell_thickness = cell_coat(mesh, c, result);
  result.coat.stats = coat_statistics(result.coat.cell_thickness,
                                      Eigen::VectorXd::Constant(result.coat.cell_thickness.size(), c.du * c.dv),
                                      result.coat.cell_counted);
  clock.stop("coat");
  report("coat", 1.0);

  result.feasible = true;
  return result;
}

}  // namespace freecover
