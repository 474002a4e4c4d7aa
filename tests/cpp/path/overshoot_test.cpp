// Pass run-out after Stage D on analytic rasters in front of the Panda.
#include <freecover/error.hpp>
#include <freecover/path/overshoot.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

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
