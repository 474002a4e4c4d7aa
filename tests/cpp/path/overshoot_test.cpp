// Pass run-out after Stage D on analytic rasters in front of the Panda.
#include <freecover/error.hpp>
#include <freecover/path/metrics.hpp>
#include <freecover/path/overshoot.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/ik.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

using testing::cylinder_at;
using testing::panda_facing_wall;
using testing::panda_ready;
using testing::raster;
using testing::table_at;

constexpr double kSpacing = 0.03;
constexpr double kZ0 = 0.0;

PathOptions nozzle_options() {
  PathOptions o;
  o.offset = 0.10;
  o.max_angle = 10 * 3.14159265358979323846 / 180;
  o.tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  return o;
}

// The timer at `speed` m/s for the nozzle of nozzle_options.
TimingOptions nozzle_timing(const PathOptions& o, double speed) {
  TimingOptions timing;
  timing.speed = speed;
  timing.tool = o.tool;
  timing.offset = o.offset;
  return timing;
}

// Three passes along y on the table; the climb between passes (world x between two passes' lines) connects.
std::vector<Waypoint> table_raster() {
  std::vector<Waypoint> w = raster(table_at(0.10), 0.10, kZ0, kSpacing, 3, 0.01);
  for (Waypoint& x : w) x.connecting = std::abs(x.point.x() - (0.3 + kZ0 + x.pass * kSpacing)) > 1e-9;
  return w;
}

struct Planned {
  std::vector<Waypoint> waypoints;
  PathResult path;
};

Planned planned(const RobotModel& robot, const PathOptions& o) {
  Planned p{table_raster(), {}};
  p.path = plan_path(robot, p.waypoints, panda_ready(), o);
  return p;
}

void expect_continuous(const RobotModel& robot, const PathOptions& o, const Planned& p) {
  ASSERT_EQ(p.path.joints.size(), p.waypoints.size());
  ASSERT_EQ(p.path.poses.size(), p.waypoints.size());
  ASSERT_EQ(p.path.psi.size(), p.waypoints.size());
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    SCOPED_TRACE("waypoint " + std::to_string(i));
    const Eigen::Isometry3d executed = robot.fk(p.path.joints[i]) * o.tool;
    EXPECT_LT((executed.translation() - p.path.poses[i].translation()).norm(), 1e-6);
    EXPECT_TRUE(robot.within_limits(p.path.joints[i]));
    EXPECT_LT((p.path.poses[i].translation() + o.offset * p.path.poses[i].linear().col(2) - p.waypoints[i].point).norm(),
              1e-9);
    if (i > 0) EXPECT_LE((p.path.joints[i] - p.path.joints[i - 1]).cwiseAbs().maxCoeff(), o.max_joint_step);
  }
}

// The pass end that the off-part waypoint i extends: back over the run-out to its pass's last waypoint,
// or else forward over the lead-in to its pass's first.
std::size_t extended_end(const std::vector<Waypoint>& w, std::size_t i) {
  std::size_t j = i;
  while (j > 0 && w[j].off_part) --j;
  if (!w[j].off_part && !w[j].connecting && w[j].pass == w[i].pass) return j;
  for (j = i; w[j].off_part;) ++j;
  return j;
}

// On the flat table the passes do not turn, so neither do their run-outs.
TEST(Overshoot, EveryPassRunsPastBothEndsAlongItsLineWithTheOrientationHeld) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const std::vector<Waypoint> before = p.waypoints;
  const PathResult path_before = p.path;
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step);
  EXPECT_EQ(r.ends, 6);
  EXPECT_EQ(r.shortened, 0) << r.note;
  EXPECT_TRUE(r.note.empty());
  EXPECT_EQ(r.added, 18);  // 3 cm in the passes' own 1 cm steps, at 6 ends
  ASSERT_EQ(p.waypoints.size(), before.size() + 18);
  expect_continuous(robot, o, p);

  // The original waypoints are all there, in order, with their configurations.
  std::size_t next = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    const Waypoint& w = p.waypoints[i];
    if (w.off_part) {
      EXPECT_EQ(w.cell, -1);
      EXPECT_FALSE(w.connecting);
      EXPECT_EQ(w.face, -1);
      continue;
    }
    ASSERT_LT(next, before.size());
    EXPECT_EQ(w.cell, before[next].cell);
    EXPECT_EQ(p.path.joints[i], path_before.joints[next]);
    ++next;
  }
  EXPECT_EQ(next, before.size());

  // Each run-out continues the pass along y by 3 cm, at the pass's x, with the end's orientation.
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    if (!p.waypoints[i].off_part) continue;
    const std::size_t end = extended_end(p.waypoints, i);
    const Waypoint& w = p.waypoints[i];
    const Waypoint& e = p.waypoints[end];
    EXPECT_EQ(w.pass, e.pass);
    EXPECT_NEAR(w.point.x(), e.point.x(), 1e-9);
    EXPECT_NEAR(w.point.z(), e.point.z(), 1e-9);
    EXPECT_GT(std::abs(w.point.y()), 0.10 - 1e-9);  // beyond the pass's ends at y = +-0.10
    EXPECT_LE(std::abs(w.point.y()), 0.13 + 1e-9);
    EXPECT_LT(Eigen::AngleAxisd(p.path.poses[i].linear().transpose() * p.path.poses[end].linear()).angle(), 1e-9);
  }
  // The farthest run-out point of each end is exactly 3 cm out.
  int full = 0;
  for (const Waypoint& w : p.waypoints)
    if (w.off_part && std::abs(std::abs(w.point.y()) - 0.13) < 1e-9) ++full;
  EXPECT_EQ(full, 6);
}

// A pass cut down to one cell (the rest of it connecting, as a detour leaves it) comes from Stage C as that
// step doubled, each twin with its pass's line as chord, outward: the table raster's pass 1 so.
struct LoneStroke {
  Planned p;
  std::size_t lone = 0;  // the first twin
  Eigen::Vector3d along = Eigen::Vector3d::Zero();
};

LoneStroke lone_stroke(const RobotModel& robot, const PathOptions& o) {
  LoneStroke s{{table_raster(), {}}, 0, {}};
  std::vector<Waypoint>& w = s.p.waypoints;
  std::vector<std::size_t> pass1;
  for (std::size_t i = 0; i < w.size(); ++i)
    if (w[i].pass == 1 && !w[i].connecting) pass1.push_back(i);
  EXPECT_GE(pass1.size(), 5u);
  s.along = (w[pass1.back()].point - w[pass1.front()].point).normalized();
  s.lone = pass1[pass1.size() / 2];
  for (std::size_t i : pass1) w[i].connecting = i != s.lone;
  w.insert(w.begin() + static_cast<std::ptrdiff_t>(s.lone) + 1, w[s.lone]);
  w[s.lone].line_chord = -0.02 * s.along;
  w[s.lone + 1].line_chord = 0.02 * s.along;
  s.p.path = plan_path(robot, w, panda_ready(), o);
  return s;
}

// ... it runs out both ways in the passes' steps.
TEST(Overshoot, ALoneDoubledStepRunsOutBothWaysInCellSteps) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  LoneStroke s = lone_stroke(robot, o);
  Planned& p = s.p;
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const Eigen::Vector3d centre = p.waypoints[s.lone].point;
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step);
  EXPECT_EQ(r.shortened, 0) << r.note;
  EXPECT_EQ(r.added, 18);  // 3 cm in 1 cm steps at the 4 ends of passes 0 and 2 and the lone step's 2
  expect_continuous(robot, o, p);
  std::vector<double> out;  // the lone step's run-out points, signed distance along its pass from the cell
  for (const Waypoint& w : p.waypoints)
    if (w.off_part && w.pass == 1) {
      EXPECT_LT((w.point - centre - (w.point - centre).dot(s.along) * s.along).norm(), 1e-9);  // on its line
      out.push_back((w.point - centre).dot(s.along));
    }
  std::sort(out.begin(), out.end());
  const std::vector<double> expected = {-0.03, -0.02, -0.01, 0.01, 0.02, 0.03};
  ASSERT_EQ(out.size(), expected.size());
  for (std::size_t k = 0; k < out.size(); ++k) EXPECT_NEAR(out[k], expected[k], 1e-9);
}

// A cylinder of radius 0.1 m about the line along x below `cell`, tangent to the table there, in a strip
// 5 cm either side of it: the part along a TCP's tool axis.
SpotFunction cylinder_below(const Eigen::Vector3d& cell) {
  constexpr double kRadius = 0.10;
  const Eigen::Vector3d centre = cell - kRadius * Eigen::Vector3d::UnitZ();
  return [=](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const Eigen::Vector3d from = tcp.translation() - centre, axis = tcp.linear().col(2);
    const Eigen::Vector2d f(from.y(), from.z()), a(axis.y(), axis.z());
    const double qa = a.squaredNorm(), qb = 2 * f.dot(a), qc = f.squaredNorm() - kRadius * kRadius;
    const double disc = qb * qb - 4 * qa * qc;
    if (qa < 1e-12 || disc < 0) return std::nullopt;
    const double t = (-qb - std::sqrt(disc)) / (2 * qa);
    const Eigen::Vector3d point = tcp.translation() + t * axis;
    const Eigen::Vector3d normal(0, point.y() - centre.y(), point.z() - centre.z());
    if (t < 0 || std::abs(point.y() - cell.y()) > 0.05 || normal.z() <= 0) return std::nullopt;
    return Spot{point, normal.normalized(), t};
  };
}

// The lone stroke over a part that curves away under its run-outs: a cylinder of radius 0.1 m about the
// line along x below the cell, tangent to the table there, in a strip 5 cm either side of the cell. The
// stroke's tool is held (a pass of one point turns at no rate), so 3 cm out its axis would lean 17 deg from
// the normal it meets; held to the part (RunOutSurface) each run-out pose over it leans at most max_tilt
// and meets it at the standoff, its waypoint at that point with the normal there.
TEST(Overshoot, ALoneStrokesRunOutsOverThePartAreHeldToIt) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const LoneStroke s = lone_stroke(robot, o);
  ASSERT_TRUE(s.p.path.feasible) << s.p.path.reason;
  const Eigen::Vector3d cell = s.p.waypoints[s.lone].point;
  const SpotFunction bent = cylinder_below(cell);
  for (const bool held : {false, true}) {
    SCOPED_TRACE(held ? "held to the part" : "on its line");
    Planned p = s.p;
    const RunOutSurface surface = held ? RunOutSurface{bent, 0.5 * o.max_angle, 1e-3} : RunOutSurface{};
    const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, {}, 0.0, surface);
    EXPECT_EQ(r.shortened, 0) << r.note;
    double worst = 0;
    int over_part = 0;
    for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
      const Waypoint& w = p.waypoints[i];
      if (!w.off_part || w.connecting || w.pass != 1) continue;
      const std::optional<Spot> hit = bent(p.path.poses[i]);
      ASSERT_TRUE(hit.has_value()) << i;
      ++over_part;
      worst = std::max(worst, spot_tilt(p.path.poses[i], *hit));
      EXPECT_LT(((robot.fk(p.path.joints[i]) * o.tool).translation() - p.path.poses[i].translation()).norm(), 1e-6);
      if (!held) continue;
      EXPECT_NEAR(hit->distance, o.offset, 1e-9);
      EXPECT_LT((w.point - hit->point).norm(), 1e-9);
      EXPECT_LT((w.normal - hit->normal).norm(), 1e-9);
    }
    EXPECT_EQ(over_part, 6);
    if (held) EXPECT_LE(worst, 0.5 * o.max_angle + 1e-9);
    else EXPECT_GT(worst, 15 * 3.14159265358979323846 / 180);
  }
}

// The same stroke with its spray on only across its cell (Waypoint::spray_out 5 mm each way, as Stage C's
// trim_lone_sprays gives it): each end has one spray-on step, at 5 mm, held to the part; the rest of its
// run-out is run-up (connecting: spray off), not held, so it leans freely over the cylinder.
TEST(Overshoot, ALoneStrokeSpraysOnlyAcrossItsCellAndItsRunOutLeansFreely) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  LoneStroke s = lone_stroke(robot, o);
  ASSERT_TRUE(s.p.path.feasible) << s.p.path.reason;
  const Eigen::Vector3d cell = s.p.waypoints[s.lone].point;
  const SpotFunction bent = cylinder_below(cell);
  Planned p = s.p;
  p.waypoints[s.lone].spray_out = p.waypoints[s.lone + 1].spray_out = 0.005;
  const RunOutSurface surface{bent, 0.5 * o.max_angle, 1e-3};
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, {}, 0.0, surface);
  EXPECT_EQ(r.shortened, 0) << r.note;
  int on = 0, off = 0;
  double worst_off = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    const Waypoint& w = p.waypoints[i];
    if (!w.off_part || w.pass != 1) continue;
    const std::optional<Spot> hit = bent(p.path.poses[i]);
    ASSERT_TRUE(hit.has_value()) << i;
    if (!w.connecting) {
      ++on;
      EXPECT_LE(spot_tilt(p.path.poses[i], *hit), surface.max_tilt + 1e-9);
      EXPECT_LE(std::abs(hit->distance - o.offset), surface.max_offset_error + 1e-9);  // within the band
    } else {
      ++off;
      EXPECT_TRUE(w.run_up);
      worst_off = std::max(worst_off, spot_tilt(p.path.poses[i], *hit));
    }
  }
  EXPECT_EQ(on, 2);
  EXPECT_EQ(off, 6);  // 1, 2 and 3 cm out each way
  EXPECT_GT(worst_off, 0.5 * o.max_angle);  // not held: no paint lands there
}

// The lone stroke timed at 10 cm/s: its lead-in lies on the part (the table), so the spot must be at speed
// from the first sample that sprays. With a run-up (add_overshoot's `speed`) it is, all along the lead-in,
// the cell and the run-out; without one the spot comes out of the corner at the lead-in's tip slow.
TEST(Overshoot, ALoneStrokeWithARunUpSpraysAtSpeedFromItsFirstSprayingSample) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  constexpr double kSpeed = 0.10;
  for (double run_up_speed : {0.0, kSpeed}) {
    SCOPED_TRACE("run-up for " + std::to_string(run_up_speed) + " m/s");
    LoneStroke s = lone_stroke(robot, o);
    Planned& p = s.p;
    ASSERT_TRUE(p.path.feasible) << p.path.reason;
    const Eigen::Vector3d centre = p.waypoints[s.lone].point;
    const OvershootResult r =
        add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, {}, run_up_speed);
    EXPECT_EQ(r.shortened, 0) << r.note;
    expect_continuous(robot, o, p);
    std::vector<int> spray;
    double first = INFINITY, last = -INFINITY;  // signed distances along the stroke of its spraying waypoints
    int run_ups = 0;
    for (const Waypoint& w : p.waypoints) {
      spray.push_back(w.connecting ? 0 : 1);
      const double d = (w.point - centre).dot(s.along);
      // (pass 0's run-down carries pass 1's number, the pass it moves on to: only the stroke's own line)
      if (w.pass != 1 || !w.off_part || (w.point - centre - d * s.along).norm() > 1e-9) continue;
      if (w.run_up) {  // spray off, past the 3 cm the spray reaches
        ++run_ups;
        EXPECT_TRUE(w.connecting);
        EXPECT_GT(std::abs(d), 0.03 + 1e-9);
        EXPECT_LE(std::abs(d), 0.03 + 0.05 + 1e-9);
      } else if (!w.connecting) {
        first = std::min(first, d);
        last = std::max(last, d);
      }
    }
    EXPECT_NEAR(first, -0.03, 1e-9);
    EXPECT_NEAR(last, 0.03, 1e-9);
    EXPECT_EQ(run_ups > 0, run_up_speed > 0);
    const TimingOptions timing = nozzle_timing(o, kSpeed);
    const Trajectory t = time_trajectory(robot, p.path.joints, spray, timing);
    ASSERT_TRUE(t.fault.empty()) << t.fault;
    // The stroke's spraying samples: the spot within 3 cm of the cell along pass 1's line.
    double slowest = INFINITY;
    int samples = 0;
    for (std::size_t k = 1; k < t.time.size(); ++k) {
      if (!t.spray[k] || !t.spray[k - 1]) continue;
      const Eigen::Vector3d spot = t.spot.row(static_cast<Eigen::Index>(k)).transpose();
      const Eigen::Vector3d rel = spot - centre;
      if ((rel - rel.dot(s.along) * s.along).norm() > 0.005 || std::abs(rel.dot(s.along)) > 0.03 + 1e-6) continue;
      ++samples;
      slowest = std::min(slowest, t.spot_speed[k]);
    }
    EXPECT_GT(samples, 50);  // 6 cm at 10 cm/s, 10 ms apart
    if (run_up_speed > 0)
      EXPECT_GE(slowest, 0.95 * kSpeed);
    else
      EXPECT_LT(slowest, 0.95 * kSpeed);
  }
}

// The table z = z0 along a TCP's tool axis (normal +z), where the axis points down onto it.
SpotFunction table_spot(double z0) {
  return [=](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const Eigen::Vector3d axis = tcp.linear().col(2);
    if (axis.z() > -1e-9) return std::nullopt;
    const double t = (z0 - tcp.translation().z()) / axis.z();
    if (t < 0) return std::nullopt;
    return Spot{tcp.translation() + t * axis, Eigen::Vector3d::UnitZ(), t};
  };
}

// A lone stroke whose pose leans 8 deg across its line (Stage D holds a waypoint within alpha, 10 deg), its
// spray on 5 mm each way (trim_lone_sprays), its run-outs held to the table at half alpha, and a check that
// fails every step turning the tool more than 1 deg toward the normal (as a wrist joint at its limit does on
// the corpus's wavy panels): both run-outs' first steps, turned upright to 5 deg, fail. The stroke must still
// paint its cell: its ends go on leaning as it does, and the timed spot sprays across the cell.
TEST(Overshoot, ALoneStrokeWhoseRunOutsCannotTurnUprightStillPaintsItsCell) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  LoneStroke s = lone_stroke(robot, o);
  Planned& p = s.p;
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const Eigen::Vector3d cell = p.waypoints[s.lone].point;
  Eigen::Isometry3d leant = p.path.poses[s.lone];
  leant.linear() = Eigen::AngleAxisd(8 * 3.14159265358979323846 / 180, s.along) * leant.linear();
  leant.translation() = cell - o.offset * leant.linear().col(2);
  IkOptions ik;
  ik.tool = o.tool;
  const IkResult q = solve_ik(robot, leant, p.path.joints[s.lone], ik);
  ASSERT_TRUE(q.success) << q.reason;
  for (std::size_t k : {s.lone, s.lone + 1}) {
    p.path.poses[k] = leant;
    p.path.joints[k] = q.q;
    p.waypoints[k].spray_out = 0.005;
  }
  const SpotFunction table = table_spot(cell.z());
  const auto tilt = [&](const Eigen::VectorXd& joints) {
    const Eigen::Isometry3d tcp = robot.fk(joints) * o.tool;
    return spot_tilt(tcp, *table(tcp));
  };
  const StepBlocked upright = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return tilt(b) < tilt(a) - 3.14159265358979323846 / 180;
  };
  const RunOutSurface surface{table, 0.5 * o.max_angle, 1e-3};
  add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, upright, 0.0, surface);
  std::vector<int> spray;
  for (const Waypoint& w : p.waypoints) spray.push_back(w.connecting ? 0 : 1);
  const TimingOptions timing = nozzle_timing(o, 0.10);
  const Trajectory t = time_trajectory(robot, p.path.joints, spray, timing, table);
  ASSERT_TRUE(t.fault.empty()) << t.fault;
  UvCell lone;
  lone.point = cell;
  // Within 3 mm (passes 0 and 2 spray 3 cm away): the spot sprays across the cell itself.
  EXPECT_TRUE(cells_missed_by_spot({lone}, spray_spot_path(robot, o.tool, t, o.offset), t.spray, 0.003).empty());
  const std::vector<char> painted = painted_samples(t);
  for (std::size_t k = 0; k < painted.size(); ++k)
    if (painted[k]) EXPECT_LE(t.psi[k], o.max_angle) << "sample " << k;
}

// Where the spray goes off (Waypoint::spray_out) a hair from one of the extension's 1 cm steps (at its tip,
// as the overshoot in m and a run_out in uv gave it on curved parts, or inside it), that step moves there:
// no step between spray on and off is shorter than a quarter step (a hair's step is a corner the timer's
// blend turns in no distance: its profile stalled, or broke the jerk limit). One that near the pass end
// sprays none of the extension.
TEST(Overshoot, TheSprayGoesOffOnAStepNeverAHairFromOne) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  constexpr double kHair = 2e-5, kStep = 0.01;
  for (const auto& [spray_out, sprayed_to] :
       std::vector<std::pair<double, double>>{{0.03 - kHair, 0.03 - kHair}, {0.01 + kHair, 0.01 + kHair}, {kHair, 0.0}}) {
    SCOPED_TRACE("spray_out " + std::to_string(spray_out));
    Planned p = planned(robot, o);
    ASSERT_TRUE(p.path.feasible) << p.path.reason;
    for (Waypoint& w : p.waypoints) w.spray_out = spray_out;  // (the pass ends read it)
    const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, {}, 0.10);
    EXPECT_EQ(r.shortened, 0) << r.note;
    expect_continuous(robot, o, p);
    std::vector<int> spray;
    for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
      const Waypoint& w = p.waypoints[i];
      spray.push_back(w.connecting ? 0 : 1);
      if (i > 0) EXPECT_GE((w.point - p.waypoints[i - 1].point).norm(), 0.25 * kStep - 1e-12) << i;
    }
    // Each end's spraying extension reaches sprayed_to out, no farther.
    std::vector<double> farthest(p.waypoints.size(), 0.0);
    for (std::size_t i = 0; i < p.waypoints.size(); ++i)
      if (p.waypoints[i].off_part && !p.waypoints[i].connecting) {
        const std::size_t end = extended_end(p.waypoints, i);
        farthest[end] = std::max(farthest[end], (p.waypoints[i].point - p.waypoints[end].point).norm());
      }
    int ends = 0;
    for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
      const Waypoint& w = p.waypoints[i];
      const bool end = !w.off_part && !w.connecting &&
                       (i == 0 || p.waypoints[i - 1].off_part || i + 1 == p.waypoints.size() || p.waypoints[i + 1].off_part);
      if (!end) continue;
      ++ends;
      EXPECT_NEAR(farthest[i], sprayed_to, 1e-9) << i;
    }
    EXPECT_EQ(ends, 6);
    const TimingOptions timing = nozzle_timing(o, 0.10);
    const Trajectory t = time_trajectory(robot, p.path.joints, spray, timing);
    EXPECT_TRUE(t.fault.empty()) << t.fault;
  }
}

TEST(Overshoot, AnExtensionOutOfReachIsShortenedAndSaidSo) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const std::size_t m = p.waypoints.size();
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 1.5, o.max_joint_step);  // past reach
  EXPECT_EQ(r.ends, 6);
  EXPECT_GT(r.shortened, 0);
  EXPECT_NE(r.note.find("shorter overshoot"), std::string::npos) << r.note;
  EXPECT_EQ(p.waypoints.size(), m + r.added);
  expect_continuous(robot, o, p);
  for (const Waypoint& w : p.waypoints) EXPECT_LT(std::abs(w.point.y()), 0.10 + 1.5);
}

// Every run-out cut short 2 cm past its pass end (a check blocks each step whose TCP goes farther), so no
// run-up fits beyond it: timed at 10 cm/s, the spot must still be at speed wherever the spray is on, the
// switch moved inward along the cut run-out, and the run-outs still spray from their pass ends.
TEST(Overshoot, ARunOutCutShortSwitchesTheSprayWhereTheSpotIsAtSpeed) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  constexpr double kSpeed = 0.10, kCut = 0.02;
  Planned p = planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const StepBlocked past_cut = [&](const Eigen::VectorXd&, const Eigen::VectorXd& b) {
    return std::abs((robot.fk(b) * o.tool).translation().y()) > 0.10 + kCut + 1e-6;
  };
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.05, o.max_joint_step, past_cut, kSpeed);
  EXPECT_EQ(r.shortened, r.ends) << r.note;
  expect_continuous(robot, o, p);
  std::vector<int> spray;
  int sprayed_out = 0;  // run-out waypoints that still spray
  for (const Waypoint& w : p.waypoints) {
    spray.push_back(w.connecting ? 0 : 1);
    if (w.off_part && !w.connecting) ++sprayed_out;
  }
  EXPECT_GT(sprayed_out, 0);
  const TimingOptions timing = nozzle_timing(o, kSpeed);
  const Trajectory t = time_trajectory(robot, p.path.joints, spray, timing);
  ASSERT_TRUE(t.fault.empty()) << t.fault;
  double slowest = INFINITY;
  for (std::size_t k = 1; k < t.time.size(); ++k)
    if (t.spray[k] && t.spray[k - 1]) slowest = std::min(slowest, t.spot_speed[k]);
  EXPECT_GE(slowest, 0.95 * kSpeed);
}

TEST(Overshoot, PassesThatRunOnIntoEachOtherAreExtendedOnlyAtThePathsEnds) {
  // As a spiral's turns: no connecting move between the passes, so the spray never stops in between.
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p{table_raster(), {}};
  for (Waypoint& w : p.waypoints) w.connecting = false;
  p.path = plan_path(robot, p.waypoints, panda_ready(), o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step);
  EXPECT_EQ(r.ends, 2);
  EXPECT_EQ(r.added, 6);
  EXPECT_TRUE(p.waypoints.front().off_part);
  EXPECT_TRUE(p.waypoints.back().off_part);
  expect_continuous(robot, o, p);
}

TEST(Overshoot, AnEndThatAsksForALongerRunOutGetsItAlongItsLine) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  for (double overshoot : {0.03, 0.0}) {
    SCOPED_TRACE("overshoot " + std::to_string(overshoot));
    Planned p = planned(robot, o);
    ASSERT_TRUE(p.path.feasible) << p.path.reason;
    // The last waypoint of the first pass (its end at y = +-0.10) asks for 7 cm.
    std::size_t end = 0;
    while (end + 1 < p.waypoints.size() && !p.waypoints[end + 1].connecting) ++end;
    p.waypoints[end].run_out = 0.07;
    const Eigen::Vector3d end_point = p.waypoints[end].point;
    const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, overshoot, o.max_joint_step);
    EXPECT_EQ(r.shortened, 0) << r.note;
    EXPECT_EQ(r.ends, overshoot > 0 ? 6 : 1);
    EXPECT_EQ(r.added, (overshoot > 0 ? 15 : 0) + 7);  // 1 cm steps
    expect_continuous(robot, o, p);
    double farthest = 0.0;
    for (const Waypoint& w : p.waypoints)
      if (w.off_part && w.pass == 0) {
        EXPECT_EQ(w.run_out, 0.0);
        EXPECT_NEAR(w.point.x(), end_point.x(), 1e-9);
        farthest = std::max(farthest, std::abs(w.point.y()) - std::abs(end_point.y()));
      }
    EXPECT_NEAR(farthest, 0.07, 1e-9);
  }
}

TEST(Overshoot, AnEndWhoseTipCannotMoveOnGoesBackAlongItsOwnConfigurationsWithTheSprayOff) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  // The first pass's end and the second's start; the climb between them has two connecting waypoints.
  std::size_t end = 0;
  while (end + 1 < p.waypoints.size() && !p.waypoints[end + 1].connecting) ++end;
  const std::size_t start = end + 3;
  ASSERT_TRUE(p.waypoints[end + 1].connecting && p.waypoints[end + 2].connecting && !p.waypoints[start].connecting);
  const Eigen::VectorXd q_end = p.path.joints[end], q_after = p.path.joints[end + 1];
  const Eigen::VectorXd q_start = p.path.joints[start], q_before = p.path.joints[start - 1];
  // A body between every run-out configuration and the climb: only the pass's own end and start may move on.
  const StepBlocked blocked = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    const auto cut = [](const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& climb,
                        const Eigen::VectorXd& pass) { return x == climb && y != pass; };
    return cut(a, b, q_after, q_end) || cut(b, a, q_after, q_end) || cut(a, b, q_before, q_start) ||
           cut(b, a, q_before, q_start);
  };
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, blocked);
  EXPECT_EQ(r.shortened, 0) << r.note;
  EXPECT_EQ(r.returned, 2);
  EXPECT_NE(r.note.find("go back along their overshoot"), std::string::npos) << r.note;
  EXPECT_EQ(r.added, 18 + 2 * 3);  // each way back: two run-out configurations and the end's own
  expect_continuous(robot, o, p);

  std::size_t e = 0;
  while (p.path.joints[e] != q_end) ++e;
  // Out 3 cm spraying, back through the same configurations with the spray off, to the end's own, then the climb.
  for (int k = 1; k <= 3; ++k) EXPECT_TRUE(p.waypoints[e + k].off_part && !p.waypoints[e + k].connecting) << k;
  EXPECT_NEAR(std::abs(p.waypoints[e + 3].point.y()), 0.13, 1e-9);
  EXPECT_EQ(p.path.joints[e + 4], p.path.joints[e + 2]);
  EXPECT_EQ(p.path.joints[e + 5], p.path.joints[e + 1]);
  EXPECT_EQ(p.path.joints[e + 6], q_end);
  for (int k = 4; k <= 6; ++k) EXPECT_TRUE(p.waypoints[e + k].connecting) << k;
  EXPECT_TRUE(p.waypoints[e + 4].off_part && p.waypoints[e + 5].off_part && !p.waypoints[e + 6].off_part);
  EXPECT_EQ(p.waypoints[e + 6].cell, p.waypoints[e].cell);
  EXPECT_EQ(p.path.joints[e + 7], q_after);
  // The lead-in mirrored: from the climb to the start's own configuration, out along the lead-in with the
  // spray off, and back in spraying.
  std::size_t s = e + 7;
  while (p.path.joints[s] != q_before) ++s;
  EXPECT_EQ(p.path.joints[s + 1], q_start);
  EXPECT_TRUE(p.waypoints[s + 1].connecting && p.waypoints[s + 2].connecting && p.waypoints[s + 3].connecting);
  EXPECT_EQ(p.path.joints[s + 2], p.path.joints[s + 6]);
  EXPECT_EQ(p.path.joints[s + 3], p.path.joints[s + 5]);
  for (int k = 4; k <= 6; ++k) EXPECT_TRUE(p.waypoints[s + k].off_part && !p.waypoints[s + k].connecting) << k;
  EXPECT_EQ(p.path.joints[s + 7], q_start);
  EXPECT_FALSE(p.waypoints[s + 7].connecting);
}

// Three passes along the arc of a vertical cylinder of radius 0.25 m facing the base: the tool turns with the
// normal, 4 rad per m of pass.
constexpr double kRadius = 0.25;
constexpr double kHalfArc = 0.10;

Planned cylinder_planned(const RobotModel& robot, const PathOptions& o) {
  Planned p{raster(cylinder_at(0.65, kRadius), kHalfArc, 0.75, kSpacing, 3, 0.01), {}};
  // The climbs between passes (constant arc position, changing height) connect.
  for (std::size_t i = 1; i < p.waypoints.size(); ++i)
    p.waypoints[i].connecting = std::abs(p.waypoints[i].point.z() - (0.75 + p.waypoints[i].pass * kSpacing)) > 1e-9;
  p.path = plan_path(robot, p.waypoints, panda_facing_wall(), o);
  return p;
}

double turn(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
}

// The pass end a run-out (or lead-in) waypoint i belongs to, and the pass waypoint two back from that end.
std::pair<std::size_t, std::size_t> end_and_inner(const std::vector<Waypoint>& w, std::size_t i) {
  const std::size_t end = extended_end(w, i);
  return {end, end > i ? end + 2 : end - 2};
}

// The joints' rate (rad/m of spot travel) over the step from waypoint a to b.
Eigen::VectorXd rate(const Planned& p, std::size_t a, std::size_t b) {
  return (p.path.joints[b] - p.path.joints[a]) / (p.waypoints[b].point - p.waypoints[a].point).norm();
}

// The largest change of the joints' rate at each pass end with a run-out, rad/m: from the pass's last step to
// the run-out's first.
double largest_rate_change_at_the_ends(const Planned& p) {
  double worst = 0.0;
  for (std::size_t i = 1; i + 1 < p.waypoints.size(); ++i) {
    const Waypoint& w = p.waypoints[i];
    if (w.off_part || w.connecting) continue;
    for (int out : {-1, 1}) {
      const std::size_t o = i + out, in = i - out;
      if (!p.waypoints[o].off_part || p.waypoints[in].off_part || p.waypoints[in].connecting) continue;
      worst = std::max(worst, (rate(p, i, o) - rate(p, in, i)).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

// Blocks any move that turns the tool with its spot past the cylinder passes' ends (world |y| beyond the arc's).
StepBlocked turning_past_the_end(const RobotModel& robot, const PathOptions& o) {
  const double y_end = kRadius * std::sin(kHalfArc / kRadius) + 1e-6;
  return [&robot, o, y_end](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    const Eigen::Isometry3d ta = robot.fk(a) * o.tool, tb = robot.fk(b) * o.tool;
    const Eigen::Vector3d spot = tb.translation() + o.offset * tb.linear().col(2);
    return std::abs(spot.y()) > y_end && turn(ta, tb) > 1e-4;  // above the IK's orientation error
  };
}

TEST(Overshoot, ARunOutTurnsOnAtItsPasssRateSoTheJointsCrossTheEdgeWithoutAKink) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = cylinder_planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step);
  EXPECT_EQ(r.ends, 6);
  EXPECT_EQ(r.shortened, 0) << r.note;
  expect_continuous(robot, o, p);
  int run_out = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    if (!p.waypoints[i].off_part) continue;
    ++run_out;
    const auto [end, inner] = end_and_inner(p.waypoints, i);
    const double rate_per_m =
        turn(p.path.poses[end], p.path.poses[inner]) / (p.waypoints[end].point - p.waypoints[inner].point).norm();
    EXPECT_NEAR(rate_per_m, 1 / kRadius, 0.05 / kRadius);  // the pass turns with the cylinder's normal
    const double d = (p.waypoints[i].point - p.waypoints[end].point).norm();
    EXPECT_NEAR(turn(p.path.poses[i], p.path.poses[end]), d * rate_per_m, 1e-6);
  }
  EXPECT_EQ(run_out, 24);  // 3 cm in 4 steps: a 1 cm arc's chord is a little shorter than 1 cm
  // Held at the end's orientation (where the turn is blocked, next test), the run-outs change the joints'
  // rate at the edge by 7.1 rad/m; turning on, by 0.7 (the rate is the one over the pass's last two steps).
  Planned held = cylinder_planned(robot, o);
  add_overshoot(robot, o.tool, held.waypoints, held.path, 0.03, o.max_joint_step, turning_past_the_end(robot, o));
  EXPECT_LT(largest_rate_change_at_the_ends(p), 0.2 * largest_rate_change_at_the_ends(held));
}

TEST(Overshoot, WhereTheTurnIsBlockedARunOutHoldsTheEndsOrientation) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = cylinder_planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  const OvershootResult r =
      add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step, turning_past_the_end(robot, o));
  EXPECT_EQ(r.ends, 6);
  EXPECT_EQ(r.shortened, 0) << r.note;
  EXPECT_EQ(r.added, 24);
  expect_continuous(robot, o, p);
  for (std::size_t i = 0; i < p.waypoints.size(); ++i)
    if (p.waypoints[i].off_part) EXPECT_LT(turn(p.path.poses[i], p.path.poses[extended_end(p.waypoints, i)]), 1e-9);
}

// With a joint step (0.04 rad) that the turning run-outs' first steps exceed (0.05-0.08 rad) and the held ones
// keep (0.02 rad), every run-out falls back to holding the end's orientation: those are collision-checked too,
// each step (the configuration it reaches) asked of `blocked`.
TEST(Overshoot, ARunOutThatHoldsAfterTheTurnFailsIsCollisionCheckedToo) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = cylinder_planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  std::vector<Eigen::VectorXd> asked;  // the configurations each checked step reaches
  const StepBlocked recording = [&asked](const Eigen::VectorXd&, const Eigen::VectorXd& b) {
    asked.push_back(b);
    return false;
  };
  const OvershootResult r = add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, 0.04, recording);
  EXPECT_EQ(r.ends, 6);
  int run_out = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    if (!p.waypoints[i].off_part || p.waypoints[i].connecting) continue;
    ++run_out;
    SCOPED_TRACE("waypoint " + std::to_string(i));
    EXPECT_LT(turn(p.path.poses[i], p.path.poses[extended_end(p.waypoints, i)]), 1e-9);  // held
    EXPECT_TRUE(std::any_of(asked.begin(), asked.end(), [&](const Eigen::VectorXd& q) { return q == p.path.joints[i]; }));
  }
  EXPECT_EQ(run_out, 24);
}

TEST(Overshoot, RunOutsSolvedAgainFromMovedPassEndsGoOnFromThem) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = cylinder_planned(robot, o);
  ASSERT_TRUE(p.path.feasible) << p.path.reason;
  add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03, o.max_joint_step);
  const std::size_t m = p.waypoints.size();
  // Each pass's last two waypoints turned 2 deg about the spot (as the node smoothing may turn them), so
  // the pass turns faster at its end than its run-out, which went on at the old rate.
  Planned moved = p;
  IkOptions ik;
  ik.tool = o.tool;
  std::vector<int> end_of_pass(m, 0);
  for (std::size_t i = 0; i + 1 < m; ++i) {
    const Waypoint& w = p.waypoints[i];
    if (w.off_part || w.connecting || !p.waypoints[i + 1].off_part) continue;
    end_of_pass[i] = 1;
    for (std::size_t k : {i - 1, i}) {
      const double angle = (k == i ? 2.0 : 1.0) * 3.14159265358979323846 / 180;
      Eigen::Isometry3d pose = p.path.poses[k];
      const Eigen::Vector3d spot = p.waypoints[k].point;
      pose.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) * pose.linear();
      pose.translation() = spot - o.offset * pose.linear().col(2);
      const IkResult r = solve_ik(robot, pose, p.path.joints[k], ik);
      ASSERT_TRUE(r.success) << r.reason;
      moved.path.joints[k] = r.q;
      moved.path.poses[k] = pose;
    }
  }
  ASSERT_EQ(std::count(end_of_pass.begin(), end_of_pass.end(), 1), 3);
  const double kink_before = largest_rate_change_at_the_ends(moved);

  Planned kept = moved;
  EXPECT_EQ(resolve_run_outs(robot, o.tool, kept.waypoints, kept.path, o.max_joint_step, {}, end_of_pass), 0);
  for (std::size_t i = 0; i + 1 < m; ++i)
    if (end_of_pass[i]) EXPECT_EQ(kept.path.joints[i + 1], moved.path.joints[i + 1]);  // kept as flagged

  EXPECT_EQ(resolve_run_outs(robot, o.tool, moved.waypoints, moved.path, o.max_joint_step), 0);
  expect_continuous(robot, o, moved);
  for (std::size_t i = 0; i < m; ++i) {
    if (!moved.waypoints[i].off_part) {
      EXPECT_EQ(moved.path.joints[i], kept.path.joints[i]);  // only run-outs change
      continue;
    }
    const auto [end, inner] = end_and_inner(moved.waypoints, i);
    const double rate_per_m = turn(moved.path.poses[end], moved.path.poses[inner]) /
                              (moved.waypoints[end].point - moved.waypoints[inner].point).norm();
    const double d = (moved.waypoints[i].point - moved.waypoints[end].point).norm();
    EXPECT_NEAR(turn(moved.path.poses[i], moved.path.poses[end]), d * rate_per_m, 1e-6);
  }
  EXPECT_GT(kink_before, 1.0);
  EXPECT_LT(largest_rate_change_at_the_ends(moved), 0.2 * kink_before);  // 10.0 -> 0.8 rad/m

  // A run-out whose steps are all blocked keeps its configurations and is counted.
  Planned blocked = kept;
  const StepBlocked everything = [](const Eigen::VectorXd&, const Eigen::VectorXd&) { return true; };
  EXPECT_EQ(resolve_run_outs(robot, o.tool, blocked.waypoints, blocked.path, o.max_joint_step, everything), 6);
  for (std::size_t i = 0; i < m; ++i) EXPECT_EQ(blocked.path.joints[i], kept.path.joints[i]);
  EXPECT_THROW(resolve_run_outs(robot, o.tool, blocked.waypoints, blocked.path, o.max_joint_step, {}, {1, 0}),
               InvalidInputError);
}

TEST(Overshoot, ZeroIsNoChangeAndBadInputThrows) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  Planned p = planned(robot, o);
  const std::size_t m = p.waypoints.size();
  EXPECT_EQ(add_overshoot(robot, o.tool, p.waypoints, p.path, 0.0).added, 0);
  EXPECT_EQ(p.waypoints.size(), m);
  EXPECT_THROW(add_overshoot(robot, o.tool, p.waypoints, p.path, -0.01), InvalidInputError);
  p.path.joints.pop_back();
  EXPECT_THROW(add_overshoot(robot, o.tool, p.waypoints, p.path, 0.03), InvalidInputError);
}

}  // namespace
}  // namespace freecover
