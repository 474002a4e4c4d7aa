#include <freecover/error.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

using testing::panda_facing_wall;
using testing::panda_ready;
using testing::raster;
using testing::table_at;
using testing::cylinder_at;

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

Eigen::Isometry3d nozzle() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  return tool;
}

// The plane z = z0 (normal +z) seen along the tool axis from above.
SpotFunction table_spot(double z0) {
  return [z0](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const Eigen::Vector3d a = tcp.linear().col(2);
    if (a.z() > -1e-9) return std::nullopt;
    const double t = (z0 - tcp.translation().z()) / a.z();
    if (t < 0) return std::nullopt;
    return Spot{tcp.translation() + t * a, Eigen::Vector3d::UnitZ(), t};
  };
}

std::vector<Eigen::VectorXd> plan(const std::vector<Waypoint>& waypoints, const Eigen::VectorXd& start) {
  PathOptions o;
  o.tool = nozzle();
  const PathResult r = plan_path(RobotModel::builtin("panda"), waypoints, start, o);
  EXPECT_TRUE(r.feasible) << r.reason;
  return r.joints;
}

// A table raster (the tool 0.10 m above the plane z = 0.10): passes of 40 cm with the climbs between them
// marked as connecting moves.
struct TableRaster {
  std::vector<Waypoint> waypoints;
  std::vector<Eigen::VectorXd> joints;
  std::vector<int> spray;
};
const TableRaster& table_raster() {
  static const TableRaster r = [] {
    TableRaster t;
    t.waypoints = raster(table_at(0.10), 0.20, 0.0, 0.03, 4, 0.01);
    for (Waypoint& w : t.waypoints) {
      // The climbs lie between the pass lines world x = 0.3 + 0.03 k.
      const double line = (w.point.x() - 0.3) / 0.03;
      w.connecting = std::abs(line - std::round(line)) > 1e-6;
    }
    t.joints = plan(t.waypoints, panda_ready());
    for (const Waypoint& w : t.waypoints) t.spray.push_back(w.connecting ? 0 : 1);
    return t;
  }();
  return r;
}

TimingOptions timing(double speed, double period) {
  TimingOptions t;
  t.speed = speed;
  t.sample_period = period;
  t.tool = nozzle();
  return t;
}

// Every sample within the velocity, acceleration and jerk limits (the jerk both at the samples and
// between them), and the position limits.
void expect_within_limits(const RobotModel& robot, const Trajectory& tr) {
  const JointLimits& lim = robot.limits();
  ASSERT_EQ(tr.jerk.rows(), tr.q.rows());
  for (Eigen::Index s = 0; s < tr.q.rows(); ++s) {
    for (int j = 0; j < robot.dof(); ++j) {
      SCOPED_TRACE("sample " + std::to_string(s) + " joint " + std::to_string(j + 1));
      ASSERT_LE(std::abs(tr.dq(s, j)), lim.velocity[j] * (1 + 1e-9));
      ASSERT_LE(std::abs(tr.ddq(s, j)), lim.acceleration[j] * (1 + 1e-9));
      ASSERT_LE(std::abs(tr.jerk(s, j)), lim.jerk[j] * (1 + 1e-9));
      ASSERT_GE(tr.q(s, j), lim.lower[j]);
      ASSERT_LE(tr.q(s, j), lim.upper[j]);
      if (s > 0) {
        const double jerk = (tr.ddq(s, j) - tr.ddq(s - 1, j)) / (tr.time[s] - tr.time[s - 1]);
        ASSERT_LE(std::abs(jerk), lim.jerk[j] * (1 + 1e-6));
      }
    }
  }
}

// dq and ddq agree with central differences of q (the samples are one motion, not independent values).
void expect_consistent_derivatives(const Trajectory& tr) {
  for (Eigen::Index s = 1; s + 1 < tr.q.rows(); s += 7) {
    const double h = tr.time[s + 1] - tr.time[s];
    if (std::abs(h - (tr.time[s] - tr.time[s - 1])) > 1e-12) continue;
    const Eigen::VectorXd dq = (tr.q.row(s + 1) - tr.q.row(s - 1)).transpose() / (2 * h);
    // A central difference is off by up to h^2 / 6 times the jerk around the sample (its truncation
    // error), which a 0.01 s period makes comparable to 2 % of the top speed where the jerk is high.
    const Eigen::VectorXd jerk = tr.jerk.middleRows(s - 1, 3).cwiseAbs().colwise().maxCoeff().transpose();
    const Eigen::VectorXd tolerance = (h * h / 6) * jerk.array() + 0.02 * tr.dq.cwiseAbs().maxCoeff() + 1e-6;
    for (Eigen::Index j = 0; j < dq.size(); ++j)
      EXPECT_LT(std::abs(dq[j] - tr.dq(s, j)), tolerance[j]) << "sample " << s << " joint " << j + 1;
  }
}

TEST(TimeTrajectory, SamplesAreRegularAndEndAtTheLastWaypoint) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, 0.01), table_spot(0.10));
  ASSERT_EQ(tr.waypoint_time.size(), r.joints.size());
  EXPECT_EQ(tr.waypoint_time.front(), 0.0);
  EXPECT_DOUBLE_EQ(tr.waypoint_time.back(), tr.duration());
  for (size_t k = 1; k < tr.waypoint_time.size(); ++k) EXPECT_GT(tr.waypoint_time[k], tr.waypoint_time[k - 1]);
  for (size_t s = 1; s + 1 < tr.time.size(); ++s) EXPECT_NEAR(tr.time[s] - tr.time[s - 1], 0.01, 1e-12);
  EXPECT_LE(tr.time.back() - tr.time[tr.time.size() - 2], 0.01 + 1e-12);
  EXPECT_EQ(tr.q.rows(), static_cast<Eigen::Index>(tr.time.size()));
  EXPECT_EQ(tr.spray.size(), tr.time.size());
  EXPECT_LT((tr.q.row(0).transpose() - r.joints.front()).norm(), 1e-12);
  EXPECT_LT((tr.q.bottomRows(1).transpose() - r.joints.back()).norm(), 1e-12);
  expect_consistent_derivatives(tr);
}

TEST(TimeTrajectory, StartsAndEndsAtRest) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, 0.01), table_spot(0.10));
  EXPECT_LT(tr.dq.row(0).norm(), 1e-12);
  EXPECT_LT(tr.ddq.row(0).norm(), 1e-12);
  EXPECT_LT(tr.dq.bottomRows(1).norm(), 1e-9);
  EXPECT_LT(tr.ddq.bottomRows(1).norm(), 1e-9);
}

TEST(TimeTrajectory, PassesWithinTheCornerBoundOfTheWaypoints) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const double period = 0.001;
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, period), table_spot(0.10));
  const size_t m = r.joints.size();
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Index s = std::min<Eigen::Index>(std::lround(tr.waypoint_time[k] / period), tr.q.rows() - 1);
    // The corner blend passes within a sixth of the two joint steps at an interior waypoint (exactly
    // through the ends); within half a sample period of the waypoint time the joints move by at most
    // |dq| * period / 2 more.
    Eigen::VectorXd bound = Eigen::VectorXd::Zero(robot.dof());
    if (k > 0 && k + 1 < m) bound = ((r.joints[k] - r.joints[k - 1]).cwiseAbs() + (r.joints[k + 1] - r.joints[k]).cwiseAbs()) / 6;
    const double slack = tr.dq.row(s).cwiseAbs().maxCoeff() * period / 2 + 1e-9;
    for (int j = 0; j < robot.dof(); ++j)
      EXPECT_LE(std::abs(tr.q(s, j) - r.joints[k][j]), bound[j] + slack) << "waypoint " << k << " joint " << j + 1;
  }
}

TEST(TimeTrajectory, LimitsHoldOnEverySampleFromSlowToFast) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& table = table_raster();
  const auto cylinder = plan(raster(cylinder_at(0.65, 0.25), 0.15, 0.75, 0.03, 3, 0.01), panda_facing_wall());
  for (double speed : {0.05, 0.3, 2.0}) {
    SCOPED_TRACE("speed " + std::to_string(speed));
    expect_within_limits(robot, time_trajectory(robot, table.joints, table.spray, timing(speed, 0.002), table_spot(0.10)));
    expect_within_limits(robot, time_trajectory(robot, cylinder, {}, timing(speed, 0.002)));
  }
}

TEST(TimeTrajectory, TighterLimitsAreHeldToo) {
  RobotModel robot = RobotModel::builtin("panda");
  JointLimits lim = robot.limits();
  lim.velocity *= 0.3;
  lim.acceleration *= 0.1;
  lim.jerk *= 0.01;  // a jerk-bound arm: the filter window grows to 1.25 * 2 * 0.1 / 0.01 * 2 ms = 50 ms
  robot.set_limits(lim);
  const auto& table = table_raster();
  const Trajectory tr = time_trajectory(robot, table.joints, table.spray, timing(0.5, 0.002), table_spot(0.10));
  expect_within_limits(robot, tr);
  expect_consistent_derivatives(tr);
}

// One joint moving alone from rest to rest under its acceleration limit (velocity unbound): the
// time-optimal motion is bang-bang, 2 sqrt(D / a); with a velocity limit v it is D / v + v / a.
// The jerk filter adds its window, 1.25 * 2 a / j.
TEST(TimeTrajectory, SingleJointMoveMatchesTheAnalyticMinimumTime) {
  RobotModel robot = RobotModel::builtin("panda");
  JointLimits lim = robot.limits();
  const double distance = 1.0, a = lim.acceleration[0], window = 1.25 * 2 * a / lim.jerk[0];
  Eigen::VectorXd q0 = panda_ready(), q1 = q0;
  q1[0] += distance;
  // 2 sqrt(D / a) is reached only if no other joint's acceleration limit binds first: all equal to J1's.
  lim.acceleration.setConstant(a);
  lim.jerk.setConstant(lim.jerk[0]);
  lim.velocity.setConstant(1e3);
  robot.set_limits(lim);
  const Trajectory bang = time_trajectory(robot, {q0, q1}, {0, 0}, timing(0.1, 0.001));
  EXPECT_NEAR(bang.duration(), 2 * std::sqrt(distance / a) + window, 2e-3);
  expect_within_limits(robot, bang);
  const double v = 1.0;
  lim.velocity.setConstant(v);
  robot.set_limits(lim);
  const Trajectory trapezoid = time_trajectory(robot, {q0, q1}, {0, 0}, timing(0.1, 0.001));
  EXPECT_NEAR(trapezoid.duration(), distance / v + v / a + window, 2e-3);
  expect_within_limits(robot, trapezoid);
  // Half way the joint is at its peak speed (bang-bang: a * T / 2).
  const Eigen::Index mid = bang.q.rows() / 2;
  EXPECT_NEAR(bang.dq(mid, 0), std::sqrt(distance * a), 0.01 * std::sqrt(distance * a));
}

// A straight 40 cm pass over the table: the spot runs at the requested speed for all but the start
// from rest and the stop, measured from FK and the plane here, not from the timer's own spot values.
TEST(TimeTrajectory, SpotSpeedIsHeldOnAStraightPass) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto joints = plan(raster(table_at(0.10), 0.20, 0.0, 0.03, 1, 0.01), panda_ready());
  for (double speed : {0.05, 0.10, 0.20}) {
    SCOPED_TRACE("speed " + std::to_string(speed));
    const Trajectory tr = time_trajectory(robot, joints, {}, timing(speed, 0.005), table_spot(0.10));
    expect_within_limits(robot, tr);
    const SpotFunction spot = table_spot(0.10);
    double length = 0, within = 0, fastest = 0;
    for (Eigen::Index s = 1; s < tr.q.rows(); ++s) {
      const auto a = spot(robot.fk(tr.q.row(s - 1).transpose()) * nozzle());
      const auto b = spot(robot.fk(tr.q.row(s).transpose()) * nozzle());
      ASSERT_TRUE(a && b);
      const double step = (b->point - a->point).norm(), v = step / (tr.time[s] - tr.time[s - 1]);
      length += step;
      if (std::abs(v - speed) <= 0.05 * speed) within += step;
      fastest = std::max(fastest, v);
      EXPECT_NEAR(tr.spot_speed[s], v, 1e-9);
    }
    EXPECT_NEAR(length, 0.40, 0.002);
    EXPECT_GE(within / length, 0.95);
    EXPECT_LE(fastest, 1.01 * speed);
    EXPECT_NEAR(tr.within_5pct_on_pass, within / length, 1e-9);
    EXPECT_TRUE(tr.slowdowns.empty());
    // Time-optimal: the pass takes its length over the speed plus little for the start and the stop.
    EXPECT_LT(tr.duration(), 0.40 / speed + 0.2);
  }
}

// A pass whose first and last 3 cm run past the edges of a table that ends at |y| = 0.17 m (the axis misses
// it there): the start from rest and the stop fall there, and the pass figure counts the steps between two
// painted samples (spraying, the axis on the part), whatever waypoints they lie between.
TEST(TimeTrajectory, SpotSpeedLeavesOutTheSamplesPastTheEdge) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto joints = plan(raster(table_at(0.10), 0.20, 0.0, 0.03, 1, 0.01), panda_ready());
  const TimingOptions o = timing(0.20, 0.005);
  const SpotFunction table = table_spot(0.10);
  const SpotFunction cut = [&](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const std::optional<Spot> hit = table(tcp);
    return hit && std::abs(hit->point.y()) <= 0.17 ? hit : std::nullopt;
  };
  const Trajectory whole = time_trajectory(robot, joints, {}, o, table);
  const Trajectory tr = time_trajectory(robot, joints, {}, o, cut);
  const std::vector<char> painted = painted_samples(tr);
  double length = 0, within = 0;
  for (size_t s = 1; s < tr.time.size(); ++s) {
    EXPECT_EQ(painted[s], std::isfinite(tr.offset[s]) ? 1 : 0);
    if (!painted[s] || !painted[s - 1]) continue;
    const double step = tr.spot_speed[s] * (tr.time[s] - tr.time[s - 1]);
    length += step;
    if (std::abs(tr.spot_speed[s] - o.speed) <= 0.05 * o.speed) within += step;
  }
  EXPECT_NEAR(length, 0.40 - 0.06, 0.006);  // to the last sample before each edge
  EXPECT_NEAR(tr.within_5pct_on_pass, within / length, 1e-9);
  EXPECT_GT(tr.within_5pct_on_pass, whole.within_5pct_on_pass);
  EXPECT_GE(tr.within_5pct_on_pass, 0.99);
  EXPECT_TRUE(tr.slowdowns.empty());
}

// The spray's off samples lay no paint: neither the figure nor check_samples judges them, however they
// lean or stand off; painted ones are judged wherever they lie.
TEST(TimeTrajectory, OnlyPaintedSamplesAreJudged) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, 0.01), table_spot(0.10));
  ASSERT_EQ(check_samples(tr, 0.10, 1e-3, 0.01), "");
  size_t off = 0, on = 0;
  while (off < tr.time.size() && tr.spray[off]) ++off;
  while (on < tr.time.size() && !(tr.spray[on] && on > off)) ++on;
  ASSERT_LT(on, tr.time.size());
  Trajectory leaning = tr;
  leaning.psi[off] = 0.5;
  leaning.offset[off] = 0.3;
  EXPECT_EQ(check_samples(leaning, 0.10, 1e-3, 0.01), "") << "a spray-off sample";
  leaning.psi[on] = 0.5;
  EXPECT_EQ(violating_samples(leaning, 0.10, 1e-3, 0.01), std::vector<size_t>{on});
  leaning.offset[on] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(check_samples(leaning, 0.10, 1e-3, 0.01), "") << "its axis misses the part";
}

TEST(TimeTrajectory, ConnectingMovesAreUncappedAndDoNotSpray) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.05, 0.005), table_spot(0.10));
  double fastest_on = 0, fastest_off = 0;
  int switches = 0;
  for (size_t s = 1; s < tr.time.size(); ++s) {
    (tr.spray[s] && tr.spray[s - 1] ? fastest_on : fastest_off) =
        std::max(tr.spray[s] && tr.spray[s - 1] ? fastest_on : fastest_off, tr.spot_speed[s]);
    switches += tr.spray[s] != tr.spray[s - 1];
  }
  EXPECT_EQ(switches, 6);  // three climbs between four passes
  EXPECT_LE(fastest_on, 0.05 * 1.01);
  EXPECT_GT(fastest_off, 0.05 * 1.2);
  EXPECT_GE(tr.within_5pct_on_pass, 0.9);
}

TEST(TimeTrajectory, FastRequestIsSlowedToTheLimitsAndReported) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const TimingOptions opt = timing(1.5, 0.002);
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, opt, table_spot(0.10));
  expect_within_limits(robot, tr);
  ASSERT_FALSE(tr.slowdowns.empty());
  for (const Slowdown& s : tr.slowdowns) {
    EXPECT_GE(s.from_waypoint, 0);
    EXPECT_GT(s.to_waypoint, s.from_waypoint);
    EXPECT_LT(s.to_waypoint, static_cast<int>(r.joints.size()));
    EXPECT_LT(s.speed, 0.95 * opt.speed);
    EXPECT_GE(s.speed, tr.min_on_pass - 1e-12);
    EXPECT_TRUE(s.limit.rfind("velocity J", 0) == 0 || s.limit.rfind("acceleration J", 0) == 0 ||
                s.limit.rfind("jerk J", 0) == 0)
        << s.limit;
  }
  EXPECT_LT(tr.within_5pct_on_pass, 0.95);
}

// The table raster's passes end in a climb with no run-up past the spray: the spot slows for the corner while
// it still sprays and comes up to speed after the spray is back on, and the slowdowns say so; none is put
// down to a joint limit on a pass.
TEST(TimeTrajectory, SlowdownsAtASprayWithoutARunUpSaySo) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, 0.005), table_spot(0.10));
  int at_end = 0, at_start = 0;
  for (const Slowdown& s : tr.slowdowns) {
    SCOPED_TRACE("waypoints " + std::to_string(s.from_waypoint) + "-" + std::to_string(s.to_waypoint));
    at_end += s.reason == kRunUpTooShortAtEnd;
    at_start += s.reason == kRunUpTooShortAtStart;
    EXPECT_NE(s.reason, kJointLimitOnPass);
    // The run lies next to a connecting move: a waypoint at or next to its end (start) does not spray.
    const auto next_to_climb = [&](int w) {
      for (int k = std::max(w - 1, 0); k <= std::min<int>(w + 1, static_cast<int>(r.spray.size()) - 1); ++k)
        if (r.spray[static_cast<size_t>(k)] == 0) return true;
      return false;
    };
    EXPECT_TRUE(next_to_climb(s.reason == kRunUpTooShortAtEnd ? s.to_waypoint : s.from_waypoint));
  }
  EXPECT_GE(at_end, 1);
  EXPECT_GE(at_start, 1);
}

TEST(TimeTrajectory, SamplesAreCheckedForTiltAndStandoff) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& r = table_raster();
  const Trajectory tr = time_trajectory(robot, r.joints, r.spray, timing(0.10, 0.01), table_spot(0.10));
  EXPECT_EQ(check_samples(tr, 0.10, 1e-3, 0.01), "");
  const std::string standoff = check_samples(tr, 0.12, 1e-3, 0.01);
  EXPECT_NE(standoff.find("at t = 0.000 s (waypoints 0-1)"), std::string::npos) << standoff;
  EXPECT_NE(standoff.find("standoff"), std::string::npos) << standoff;
  Trajectory tilted = tr;
  size_t middle = tr.time.size() / 2;  // a painted sample (a pass's, not a climb's)
  while (!tr.spray[middle]) ++middle;
  tilted.psi[middle] = 0.2;
  const std::string tilt = check_samples(tilted, 0.10, 1e-3, 0.1);
  EXPECT_NE(tilt.find("tilts 11.46 deg"), std::string::npos) << tilt;
  EXPECT_NE(tilt.find("(1 of "), std::string::npos) << tilt;
  // Every faulted sample by index (the planner holds the nodes around each): only the tilted one here.
  EXPECT_TRUE(violating_samples(tr, 0.10, 1e-3, 0.01).empty());
  EXPECT_EQ(violating_samples(tilted, 0.10, 1e-3, 0.1), std::vector<size_t>{middle});
  const std::vector<size_t> off_band = violating_samples(tr, 0.12, 1e-3, 0.01);
  ASSERT_FALSE(off_band.empty());
  EXPECT_EQ(off_band.front(), 0u);
  EXPECT_NE(standoff.find("(" + std::to_string(off_band.size()) + " of "), std::string::npos) << standoff;
}

// A surface whose normal leans away from the tool as the spot leaves the straight joint-space lines
// between the waypoints (20 deg at 1 mm from their spot trace): what Stage B checked holds alpha = 10
// deg, the cut corners of the blends do not until the timer narrows them.
TEST(TimeTrajectory, BlendsThatBreakAlphaAreNarrowedTowardTheCheckedLines) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto joints = plan(raster(table_at(0.10), 0.05, 0.0, 0.03, 2, 0.01), panda_ready());
  std::vector<Eigen::Vector3d> trace;  // the spots of the straight lines, 0.1 mm apart or closer
  const SpotFunction table = table_spot(0.10);
  for (size_t k = 0; k + 1 < joints.size(); ++k)
    for (int i = 0; i < 100; ++i) {
      const Eigen::VectorXd q = joints[k] + (joints[k + 1] - joints[k]) * (i / 100.0);
      trace.push_back(table(robot.fk(q) * nozzle())->point);
    }
  trace.push_back(table(robot.fk(joints.back()) * nozzle())->point);
  const double lean_per_m = (20.0 * kDegToRad) / 1e-3;
  const SpotFunction leaning = [&](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    std::optional<Spot> hit = table(tcp);
    if (!hit) return hit;
    double away = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i + 1 < trace.size(); ++i) {
      const Eigen::Vector3d d = trace[i + 1] - trace[i];
      const double f = std::clamp((hit->point - trace[i]).dot(d) / std::max(d.squaredNorm(), 1e-18), 0.0, 1.0);
      away = std::min(away, (trace[i] + f * d - hit->point).norm());
    }
    const double lean = std::min(away, 2e-3) * lean_per_m;
    hit->normal = Eigen::Vector3d(0, std::sin(lean), std::cos(lean));
    return hit;
  };
  const double alpha = 10.0 * kDegToRad, tolerance = 1e-3;
  TimingOptions plain = timing(0.10, 0.002);
  const Trajectory before = time_trajectory(robot, joints, {}, plain, leaning);
  ASSERT_NE(check_samples(before, 0.10, tolerance, alpha), "") << "the corners of the blends do not lean";
  EXPECT_EQ(before.narrowed_blends, 0);
  TimingOptions repaired = plain;
  repaired.max_angle = alpha;
  repaired.offset_tolerance = tolerance;
  const Trajectory after = time_trajectory(robot, joints, {}, repaired, leaning);
  EXPECT_EQ(check_samples(after, 0.10, tolerance, alpha), "");
  EXPECT_GT(after.narrowed_blends, 0);
  expect_within_limits(robot, after);
}

// The planner's collision check (TimingOptions::collides) narrows the blends under the samples it flags:
// here a stand-in body fills the inside of every corner, so any sample off the straight lines collides,
// and after the narrowing the samples lie within narrowed_curve_deviation of the lines, the allowance
// Stage B's collision margins carry.
TEST(TimeTrajectory, BlendsThatSwingIntoABodyAreNarrowedWithinTheDeviationStageBAllowsFor) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto joints = plan(raster(table_at(0.10), 0.05, 0.0, 0.03, 2, 0.01), panda_ready());
  const auto off_lines = [&](const Eigen::VectorXd& q) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k + 1 < joints.size(); ++k) {
      const Eigen::VectorXd d = joints[k + 1] - joints[k];
      const double t = std::clamp((q - joints[k]).dot(d) / std::max(d.squaredNorm(), 1e-18), 0.0, 1.0);
      best = std::min(best, (joints[k] + t * d - q).norm());
    }
    return best;
  };
  double max_step = 0.0;
  for (size_t k = 0; k + 1 < joints.size(); ++k) max_step = std::max(max_step, (joints[k + 1] - joints[k]).cwiseAbs().maxCoeff());
  TimingOptions options = timing(0.10, 0.002);
  const double allowed = narrowed_curve_deviation(robot, options, max_step).norm();
  const auto worst = [&](const Trajectory& t) {
    double w = 0.0;
    for (Eigen::Index k = 0; k < t.q.rows(); ++k) w = std::max(w, off_lines(t.q.row(k).transpose()));
    return w;
  };
  const Trajectory before = time_trajectory(robot, joints, {}, options);
  ASSERT_GT(worst(before), 10 * allowed) << "the blends do not cut the corners";
  options.collides = [&](const Trajectory& t, std::size_t k) {
    return off_lines(t.q.row(static_cast<Eigen::Index>(k)).transpose()) > 1e-6 ||
           off_lines(t.q.row(static_cast<Eigen::Index>(k) + 1).transpose()) > 1e-6;
  };
  const Trajectory after = time_trajectory(robot, joints, {}, options);
  EXPECT_GT(after.narrowed_blends, 0);
  EXPECT_LE(worst(after), allowed);
  expect_within_limits(robot, after);
}

TEST(TimeTrajectory, SingleWaypointIsOneSampleAtRest) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Trajectory tr = time_trajectory(robot, {panda_ready()}, {}, timing(0.1, 0.01));
  EXPECT_LE(tr.duration(), 1e-3);
  EXPECT_EQ(tr.dq.norm(), 0.0);
  EXPECT_EQ(tr.waypoint_time.size(), 1u);
}

TEST(TimeTrajectory, RepeatedConfigurationSharesItsTime) {
  const RobotModel robot = RobotModel::builtin("panda");
  Eigen::VectorXd q = panda_ready();
  Eigen::VectorXd q2 = q;
  q2[0] += 0.1;
  const Trajectory tr = time_trajectory(robot, {q, q, q2}, {}, timing(0.1, 0.001));
  expect_within_limits(robot, tr);
  EXPECT_EQ(tr.waypoint_time[1], tr.waypoint_time[0]);
  EXPECT_GT(tr.waypoint_time[2], 0.0);
}

TEST(TimeTrajectory, BadInputNamesTheFieldAtFault) {
  const RobotModel robot = RobotModel::builtin("panda");
  auto message = [&](const std::vector<Eigen::VectorXd>& joints, const std::vector<int>& spray, const TimingOptions& o) {
    try {
      time_trajectory(robot, joints, spray, o);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}, {}, timing(0.1, 0.01)).find("empty"), std::string::npos);
  EXPECT_NE(message({panda_ready(), Eigen::VectorXd::Zero(3)}, {}, timing(0.1, 0.01)).find("joints[1]"),
            std::string::npos);
  EXPECT_NE(message({panda_ready()}, {1, 1}, timing(0.1, 0.01)).find("spray"), std::string::npos);
  EXPECT_NE(message({panda_ready()}, {}, timing(0.0, 0.01)).find("speed"), std::string::npos);
  EXPECT_NE(message({panda_ready()}, {}, timing(0.1, -1.0)).find("sample_period"), std::string::npos);
}

}  // namespace
}  // namespace freecover
