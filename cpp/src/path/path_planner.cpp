#include <freecover/error.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/robot/ik.hpp>
#include "geometry/angle.hpp"
#include "robot/limit_margin.hpp"
#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace freecover {
namespace {

using detail::format_deg;
using detail::kPi;
constexpr double kCartesianTolerance = 1e-9;  // m: FK round-off allowed when testing eq. 18
constexpr double kLimitTouch = 1e-6;          // rad: an IK failure this close to a limit is a joint-limit one
constexpr double kTravelMin = 1e-3;           // travel within ~0.06 deg of the approach gives no roll direction

using detail::angle_between;

// A unit vector at most `limit` rad from `centre` (unit): `v` itself, or v turned toward centre.
Eigen::Vector3d clamp_to_cone(const Eigen::Vector3d& v, const Eigen::Vector3d& centre, double limit) {
  if (angle_between(v, centre) <= limit) return v;
  const Eigen::Vector3d side = (v - v.dot(centre) * centre).normalized();
  return std::cos(limit) * centre + std::sin(limit) * side;
}

void validate(const RobotModel& robot, const std::vector<Waypoint>& waypoints, const Eigen::VectorXd& q_start,
              const PathOptions& o) {
  auto fail = [](const std::string& what) { throw InvalidInputError("plan_path: " + what); };
  if (waypoints.empty()) fail("the waypoint list is empty");
  if (q_start.size() != robot.dof())
    fail("q_start has " + std::to_string(q_start.size()) + " entries, the robot has " + std::to_string(robot.dof()) +
         " joints");
  if (!q_start.allFinite()) fail("q_start has non-finite entries");
  if (!(o.offset >= 0) || !std::isfinite(o.offset)) fail("offset must be >= 0 m, got " + std::to_string(o.offset));
  if (!(o.max_angle >= 0 && o.max_angle < kPi / 2))
    fail("max_angle must be in [0, pi/2) rad, got " + std::to_string(o.max_angle));
  if (!(o.epsilon > 0 && o.epsilon <= 1)) fail("epsilon must be in (0, 1], got " + std::to_string(o.epsilon));
  if (o.max_smoothing_rounds < 0) fail("max_smoothing_rounds must be >= 0, got " + std::to_string(o.max_smoothing_rounds));
  if (o.smoothing_window < 1) fail("smoothing_window must be >= 1, got " + std::to_string(o.smoothing_window));
  if (!(o.max_joint_step > 0)) fail("max_joint_step must be > 0 rad, got " + std::to_string(o.max_joint_step));
  if (!o.tool.matrix().allFinite()) fail("the tool transform has non-finite entries");
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (!w.point.allFinite()) fail("waypoint " + std::to_string(i) + " has a non-finite point");
    if (!w.normal.allFinite() || w.normal.norm() < 1e-9)
      fail("waypoint " + std::to_string(i) + " has a zero or non-finite normal");
  }
}

// Algorithm 3 over one path. Holds the per-waypoint state the smoothing rounds rewrite.
class PathBuilder {
 public:
  PathBuilder(const RobotModel& robot, const std::vector<Waypoint>& waypoints, const Eigen::VectorXd& q_start,
              const PathOptions& options, const std::vector<Eigen::VectorXd>& cell_seeds)
      : robot_(detail::inside_limits(robot, detail::kPathLimitMargin)),
        waypoints_(waypoints),
        q_start_(q_start),
        options_(options),
        cell_seeds_(cell_seeds) {
    const int m = static_cast<int>(waypoints.size());
    for (const Waypoint& w : waypoints) surface_approach_.push_back(-w.normal.normalized());
    approach_ = surface_approach_;
    poses_.resize(m);
    joints_.resize(m);
    ik_ok_.assign(m, false);
    ik_.mode = IkMode::Full;
    ik_.tool = options.tool;
    start_rotation_ = (robot.fk(q_start) * options.tool).linear();
  }

  PathResult run() {
    const int m = static_cast<int>(waypoints_.size());
    place(0);
    if (!ik_ok_[0]) {
      // Nothing precedes the first waypoint, so there is no orientation to smooth toward.
      record(0, failure_kind(0));
      return infeasible(0, result_.singularities.back().kind + " at the first waypoint");
    }
    for (int i = 1; i < m; ++i) {
      std::optional<std::string> kind = place(i);
      if (!kind) continue;
      const size_t episode_start = result_.singularities.size();
      int singular = i;
      record(singular, *kind);
      for (int round = 0; round < options_.max_smoothing_rounds && kind; ++round) {
        smooth(i);
        singular = replan_window(i, kind);
        const Singularity& last = result_.singularities.back();
        if (kind && (singular != last.waypoint || *kind != last.kind)) record(singular, *kind);
      }
      if (kind)
        return infeasible(singular, *kind + " persists after " + std::to_string(options_.max_smoothing_rounds) +
                                        " smoothing rounds within max_angle " + format_deg(options_.max_angle, 2));
      for (size_t s = episode_start; s < result_.singularities.size(); ++s) result_.singularities[s].fixed = true;
      result_.singularities_fixed += static_cast<int>(result_.singularities.size() - episode_start);
    }
    result_.feasible = true;
    fill_prefix(m);
    return result_;
  }

 private:
  int window_begin(int i) const { return std::max(1, i - options_.smoothing_window + 1); }

  // The rotation of waypoint k: z along its approach, roll by the chosen rule from the pose before.
  Eigen::Matrix3d orientation(int k) const {
    const Eigen::Matrix3d& before = k == 0 ? start_rotation_ : poses_[k - 1].linear();
    const Eigen::Vector3d& a = approach_[k];
    // Least change: the minimal rotation taking the previous z onto a, applied to the previous x.
    Eigen::Vector3d x = Eigen::Quaterniond::FromTwoVectors(before.col(2), a) * before.col(0);
    if (options_.roll == ToolRoll::TravelDirection) {
      const int m = static_cast<int>(waypoints_.size());
      const Eigen::Vector3d travel = waypoints_[std::min(k + 1, m - 1)].point - waypoints_[std::max(k - 1, 0)].point;
      const Eigen::Vector3d across = travel - travel.dot(a) * a;
      // The travel line has no sign: keep the previous one so reversing passes do not turn the tool.
      if (across.norm() > kTravelMin * travel.norm()) x = across.dot(x) >= 0 ? across : Eigen::Vector3d(-across);
    }
    x = (x - x.dot(a) * a).normalized();
    Eigen::Matrix3d r;
    r << x, a.cross(x), a;
    return r;
  }

  // Eq. 17 pose for waypoint k and its IK; for k >= 1 returns the singularity of the segment from
  // k-1, if any. The IK is seeded from the previous configuration (the nearest solution; q_start
  // for the first waypoint). Near a
  // joint limit that answer can slide far along the self-motion (the Panda's J1/J3 near J2 = 0) or
  // the roll can run J7 into its limit, which is no singularity of the surface, so before
  // reporting one the IK is retried from the configuration Stage B reached in the waypoint's cell
  // (on the branch the feasibility search proved connected), then, for a symmetric tool
  // (MinimalChange), with the roll about the approach left free from either seed.
  std::optional<std::string> place(int k) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = orientation(k);
    pose.translation() = waypoints_[k].point - options_.offset * approach_[k];
    poses_[k] = pose;
    const Eigen::VectorXd& previous = k == 0 ? q_start_ : joints_[k - 1];
    std::vector<const Eigen::VectorXd*> seeds = {&previous};
    const Eigen::VectorXd* cell_seed = seed_of_cell(waypoints_[k].cell);
    if (cell_seed != nullptr) seeds.push_back(cell_seed);
    for (const Eigen::VectorXd* seed : seeds) {
      solve(k, *seed);
      if (regular(k)) return std::nullopt;
    }
    if (options_.roll == ToolRoll::MinimalChange) {
      for (const Eigen::VectorXd* seed : seeds) {
        if (solve_free_roll(k, *seed) && regular(k)) return std::nullopt;
        poses_[k] = pose;
      }
    }
    // Nothing regular: Algorithm 3 works on the nearest solution.
    solve(k, previous);
    return k == 0 ? std::nullopt : check_segment(k);
  }

  // The first waypoint has no segment before it: only its IK must succeed.
  bool regular(int k) const { return k == 0 ? static_cast<bool>(ik_ok_[0]) : !check_segment(k); }

  // IK for waypoint k with the rotation about the approach free (from `seed`); on success the
  // pose takes the roll the arm reached and joints_[k] is its exact solution.
  bool solve_free_roll(int k, const Eigen::VectorXd& seed) {
    IkOptions free = ik_;
    free.mode = IkMode::FreeToolZ;
    const IkResult ik = solve_ik(robot_, poses_[k], seed, free);
    if (!ik.success) return false;
    const Eigen::Vector3d& a = approach_[k];
    Eigen::Vector3d x = (robot_.fk(ik.q) * options_.tool).linear().col(0);
    x = (x - x.dot(a) * a).normalized();
    poses_[k].linear() << x, a.cross(x), a;
    solve(k, ik.q);
    return ik_ok_[k];
  }

  void solve(int k, const Eigen::VectorXd& seed) {
    const IkResult ik = solve_ik(robot_, poses_[k], seed, ik_);
    joints_[k] = ik.q;
    ik_ok_[k] = ik.success && robot_.within_limits(ik.q);
  }

  const Eigen::VectorXd* seed_of_cell(int cell) const {
    if (cell < 0 || cell >= static_cast<int>(cell_seeds_.size())) return nullptr;
    const Eigen::VectorXd& q = cell_seeds_[cell];
    return q.size() == robot_.dof() ? &q : nullptr;
  }

  std::string failure_kind(int k) const {
    const JointLimits& lim = robot_.limits();
    const Eigen::VectorXd& q = joints_[k];
    const bool at_limit = ((q - lim.lower).minCoeff() < kLimitTouch) || ((lim.upper - q).minCoeff() < kLimitTouch);
    return at_limit ? "joint_limit" : "ik_failed";
  }

  // Section VI-A for the segment from waypoint k-1 to k: the kind of singularity, or none.
  std::optional<std::string> check_segment(int k) const {
    if (!ik_ok_[k]) return failure_kind(k);
    const Eigen::VectorXd& q0 = joints_[k - 1];
    const Eigen::VectorXd& q1 = joints_[k];
    if ((q1 - q0).cwiseAbs().maxCoeff() > options_.max_joint_step) return std::string("joint_jump");
    // Eq. 18: along the joint-space line the TCP must keep closing in on p_k.
    const Eigen::Vector3d target = poses_[k].translation();
    const int steps = static_cast<int>(std::ceil(1.0 / options_.epsilon - 1e-9));
    double distance = (poses_[k - 1].translation() - target).norm();
    for (int j = 1; j <= steps; ++j) {
      const Eigen::VectorXd q = q0 + (static_cast<double>(j) / steps) * (q1 - q0);
      const double next = ((robot_.fk(q) * options_.tool).translation() - target).norm();
      if (next > distance + kCartesianTolerance) return std::string("cartesian");
      distance = next;
    }
    return std::nullopt;
  }

  // One round of Algorithm 3's inner loop: a_k <- normalize((a_k + a_{k-1}) / 2), backwards from
  // waypoint i over the window, each kept within max_angle of -b_k.
  void smooth(int i) {
    for (int k = i; k >= window_begin(i); --k) {
      const Eigen::Vector3d sum = approach_[k] + approach_[k - 1];
      if (sum.norm() < 1e-12) continue;  // opposite approaches: no mean direction
      approach_[k] = clamp_to_cone(sum.normalized(), surface_approach_[k], options_.max_angle);
    }
  }

  // Recomputes poses and IK over the smoothed window in order; returns the first singular segment
  // there (and its kind in `kind`), or -1 with kind cleared.
  int replan_window(int i, std::optional<std::string>& kind) {
    for (int k = window_begin(i); k <= i; ++k) {
      kind = place(k);
      if (kind) return k;
    }
    return -1;
  }

  void record(int waypoint, const std::string& kind) {
    result_.singularities.push_back({waypoint, kind, false});
    ++result_.singularities_found;
  }

  PathResult infeasible(int waypoint, const std::string& why) {
    result_.feasible = false;
    result_.failed_waypoint = waypoint;
    result_.reason = "no feasible solution at waypoint " + std::to_string(waypoint) + ": " + why;
    fill_prefix(waypoint);
    return result_;
  }

  void fill_prefix(int count) {
    result_.poses.assign(poses_.begin(), poses_.begin() + count);
    result_.joints.assign(joints_.begin(), joints_.begin() + count);
    result_.psi.clear();
    for (int k = 0; k < count; ++k) result_.psi.push_back(angle_between(approach_[k], surface_approach_[k]));
  }

  const RobotModel robot_;  // the arm with its position limits kPathLimitMargin inside
  const std::vector<Waypoint>& waypoints_;
  const Eigen::VectorXd& q_start_;
  const PathOptions& options_;
  const std::vector<Eigen::VectorXd>& cell_seeds_;
  IkOptions ik_;
  Eigen::Matrix3d start_rotation_;
  std::vector<Eigen::Vector3d> surface_approach_;  // -b_k
  std::vector<Eigen::Vector3d> approach_;          // a_k
  std::vector<Eigen::Isometry3d> poses_;
  std::vector<Eigen::VectorXd> joints_;
  std::vector<bool> ik_ok_;
  PathResult result_;
};

}  // namespace

ToolRoll tool_roll_from_string(const std::string& name) {
  if (name == "travel_direction") return ToolRoll::TravelDirection;
  if (name == "minimal_change") return ToolRoll::MinimalChange;
  throw InvalidInputError("tool roll must be \"travel_direction\" or \"minimal_change\", got \"" + name + "\"");
}

const char* to_string(ToolRoll roll) {
  return roll == ToolRoll::TravelDirection ? "travel_direction" : "minimal_change";
}

PathResult plan_path(const RobotModel& robot, const std::vector<Waypoint>& waypoints, const Eigen::VectorXd& q_start,
                     const PathOptions& options) {
  return plan_path(robot, waypoints, q_start, options, {});
}

PathResult plan_path(const RobotModel& robot, const std::vector<Waypoint>& waypoints, const Eigen::VectorXd& q_start,
                     const PathOptions& options, const std::vector<Eigen::VectorXd>& cell_seeds) {
  validate(robot, waypoints, q_start, options);
  return PathBuilder(robot, waypoints, q_start, options, cell_seeds).run();
}

PathResult follow_graph(const RobotModel& robot, const std::vector<Waypoint>& waypoints,
                        const std::vector<Eigen::VectorXd>& cell_q, const PathOptions& options) {
  if (waypoints.empty()) throw InvalidInputError("follow_graph: the waypoint list is empty");
  PathResult result;
  auto fail = [&](size_t i, const std::string& why) {
    result.failed_waypoint = static_cast<int>(i);
    result.reason = "no feasible solution at waypoint " + std::to_string(i) + ": " + why;
    return result;
  };
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (w.cell < 0 || w.cell >= static_cast<int>(cell_q.size()) || cell_q[w.cell].size() != robot.dof())
      return fail(i, "its cell " + std::to_string(w.cell) + " has no configuration in G");
    const Eigen::VectorXd& q = cell_q[w.cell];
    if (i > 0) {
      Eigen::Index joint = 0;
      const double move = (q - result.joints.back()).cwiseAbs().maxCoeff(&joint);
      if (move > options.max_joint_step)
        return fail(i, robot.joint_names()[joint] + " moves " + std::to_string(move) +
                           " rad from the previous waypoint: its cell is not linked to the previous one in G");
    }
    const Eigen::Isometry3d pose = robot.fk(q) * options.tool;
    result.joints.push_back(q);
    result.poses.push_back(pose);
    result.psi.push_back(angle_between(pose.linear().col(2), -w.normal.normalized()));
  }
  result.feasible = true;
  return result;
}

}  // namespace freecover
