#include "planner/planner_scene.hpp"

#include <freecover/planner.hpp>

#include <gtest/gtest.h>

#include <map>
#include <thread>

namespace freecover::test {
namespace {

void expect_same(const PlanResult& a, const PlanResult& b) {
  ASSERT_EQ(a.feasible, b.feasible);
  EXPECT_EQ(a.reason, b.reason);
  ASSERT_EQ(a.path.joints.size(), b.path.joints.size());
  for (size_t i = 0; i < a.path.joints.size(); ++i) EXPECT_EQ(a.path.joints[i], b.path.joints[i]) << i;
  EXPECT_EQ(a.trajectory.time, b.trajectory.time);
  EXPECT_EQ(a.trajectory.q, b.trajectory.q);
}

TEST(Planner, PlansAPlateInFrontOfTheRobotEndToEnd) {
  const PlateJob job = plate_job(0.40, 0.10);
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(r.feasible) << r.failed_stage << ": " << r.reason;
  EXPECT_EQ(r.feasibility.num_components, 1);
  EXPECT_FALSE(r.waypoints().empty());
  EXPECT_EQ(r.path.joints.size(), r.waypoints().size());
  EXPECT_GT(r.trajectory.duration(), 0.0);
  for (const char* stage : {"uv_grid", "feasibility", "pattern", "path", "timing"}) EXPECT_TRUE(r.timings_s.count(stage));
  // The waypoints are in the world frame: on the plate at z = 0.10.
  for (const Waypoint& w : r.waypoints()) EXPECT_NEAR(w.point.z(), 0.10, 1e-9);
  EXPECT_LE(r.metrics.max_psi_deg, 10.0 + 1e-9);
}

// A 0.22 x 0.30 m plate (x = u, the sweep; y = v from the S_f origin at its corner y = -0.15) with a
// 2 cm tab, x in [0.08, 0.10], running on `tab` m past its edge y = 0.15: the tab's row 4 lies between
// the scan lines (along v, 2 cm cells, 4 cm apart) on rows 3 and 5 of 0..10, which end with the plate.
PlateJob tab_job(double tab) {
  PlateJob job = plate_job(0.40, 0.10);
  const double xs[] = {0.0, 0.08, 0.10, 0.22};
  job.vertices.resize(10, 3);
  job.vertices << xs[0], -0.15, 0, xs[0], 0.15, 0, xs[1], -0.15, 0, xs[1], 0.15, 0, xs[1], 0.15 + tab, 0,  //
      xs[2], -0.15, 0, xs[2], 0.15, 0, xs[2], 0.15 + tab, 0, xs[3], -0.15, 0, xs[3], 0.15, 0;
  job.faces.resize(8, 3);
  job.faces << 0, 2, 3, 0, 3, 1, 2, 5, 6, 2, 6, 3, 3, 6, 7, 3, 7, 4, 5, 8, 9, 5, 9, 6;  // normals +z
  job.config.surface_frame.translation() = Eigen::Vector3d(0, -0.15, 0);
  job.config.pattern.direction = 3.14159265358979323846 / 2;
  return job;
}

TEST(Planner, ATabBesideAPassIsCoveredByThatPassRunningOnAlongItsLine) {
  const PlateJob job = tab_job(0.10);
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_NE(r.failed_stage, "pattern") << r.reason;
  EXPECT_TRUE(r.pattern.uncovered_cells.empty());
  EXPECT_GT(r.pattern.extended_ends, 0);
  ASSERT_TRUE(r.feasible) << r.failed_stage << ": " << r.reason;
  // A pass beside the tab (u = 0.07 or 0.11) runs out along v past the plate's edge (v = 0.30) to
  // within the coverage radius of the tab's last cell (v = 0.39), farther than the overshoot.
  double reach = 0.0;
  for (const Waypoint& w : r.waypoints())
    if (w.off_part && std::abs(std::abs(w.uv.x() - 0.09) - 0.02) < 0.005) reach = std::max(reach, w.uv.y());
  EXPECT_GE(reach, 0.39 - r.pattern.coverage_radius);
  EXPECT_GT(reach, 0.29 + job.config.spray.resolved_overshoot());
}

TEST(Planner, CellsBeyondOmegaHalfOfEveryPassFailThePatternStageAndNameTheCells) {
  PlateJob job = tab_job(0.20);  // a spur: farther than a pass end may run out (the overshoot + 2 spacings)
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_FALSE(r.feasible);
  EXPECT_EQ(r.failed_stage, "pattern");
  ASSERT_FALSE(r.pattern.uncovered_cells.empty());
  EXPECT_EQ(r.pattern.uncovered, static_cast<int>(r.pattern.uncovered_cells.size()));
  for (int c : r.pattern.uncovered_cells) {
    EXPECT_NEAR(r.cells[c].uv.x(), 0.09, 1e-9);  // the tab's row
    EXPECT_GT(r.cells[c].uv.y(), 0.30 + 0.03 + 2 * 0.04);  // past the plate's edge by more than the longest run-out
  }
  EXPECT_NE(r.reason.find(std::to_string(r.pattern.uncovered) + " cells lie farther than"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("(j, k) = ("), std::string::npos) << r.reason;
  EXPECT_TRUE(r.path.joints.empty());  // Stage D did not run

  job.config.allow_uncovered = true;
  const PlanResult allowed = Planner(job.config).plan(job.vertices, job.faces);
  EXPECT_NE(allowed.failed_stage, "pattern") << allowed.reason;
  EXPECT_EQ(allowed.pattern.uncovered_cells, r.pattern.uncovered_cells);
}

TEST(Planner, APlateIsCoveredAndEveryPassRunsOutPastBothEnds) {
  PlateJob job = plate_job(0.40, 0.10);
  job.config.spray.overshoot = 0.02;
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(r.feasible) << r.failed_stage << ": " << r.reason;
  EXPECT_TRUE(r.pattern.uncovered_cells.empty());
  std::map<int, int> off_part_of_pass;
  for (const Waypoint& w : r.waypoints())
    if (w.off_part) {
      EXPECT_EQ(w.cell, -1);
      EXPECT_EQ(w.connecting, w.run_up);  // spray on past the edge; off on the run-up beyond (the gun speeding up)
      if (!w.run_up) ++off_part_of_pass[w.pass];
    }
  EXPECT_EQ(static_cast<int>(off_part_of_pass.size()), r.pattern.passes);
  // At least one step at each end; the steps follow the spacing of the pass's last two waypoints, which
  // sit where their cells' nodes aim (off the centre near the edge of reach), so there may be more.
  for (const auto& [pass, count] : off_part_of_pass) EXPECT_GE(count, 2) << pass;
  ASSERT_EQ(r.path.joints.size(), r.waypoints().size());
  for (std::size_t i = 1; i < r.path.joints.size(); ++i)
    EXPECT_LE((r.path.joints[i] - r.path.joints[i - 1]).cwiseAbs().maxCoeff(), job.config.path.max_joint_step);
}

TEST(Planner, ThePassSpacingDerivedFromTheSprayLaysAFlatCoatOnAPlate) {
  // A 0.30 x 0.24 m plate, 1 cm cells, the default 6 cm Gaussian gun, the spacing the spray model says
  // is flat (whole rows): 95 % of the area inside the band of half a spray width along the boundary
  // lies within +-10 % of the mean, as the issue asks of every job.
  PlateJob job = plate_job(0.36, 0.10, 0.30, 0.24, 0.01);
  job.config.pattern.spacing = flat_coat_spacing(job.config.spray, 0.02, 0.01);
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(r.feasible) << r.failed_stage << ": " << r.reason;
  const CoatStats& coat = r.coat.stats;
  EXPECT_GE(coat.within_10pct, 0.95) << "mean " << coat.mean_um << " um, cv " << coat.cv << ", min " << coat.min_um
                                     << ", max " << coat.max_um << ", spacing " << job.config.pattern.spacing;
  // The mean is what the flow lays at the set speed over that spacing.
  EXPECT_NEAR(coat.mean_um, job.config.spray.flow / (job.config.speed * job.config.pattern.spacing),
              0.05 * coat.mean_um);
}

TEST(Planner, APartOutOfReachIsAResultWithAReasonNotAnException) {
  const PlateJob job = plate_job(1.9, 0.10);
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.failed_stage, "feasibility");
  EXPECT_FALSE(r.reason.empty());
  EXPECT_TRUE(r.waypoints().empty());
}

TEST(Planner, ValidateNamesEveryBadField) {
  PlannerConfig c = plate_job(0.4, 0.1).config;
  c.task.offset = -0.1;
  c.du = 0;
  c.start.resize(3);
  const std::vector<std::string> problems = c.validate();
  auto mentions = [&](const std::string& field) {
    for (const std::string& p : problems)
      if (p.find(field) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(mentions("task.offset"));
  EXPECT_TRUE(mentions("du"));
  EXPECT_TRUE(mentions("start"));
  EXPECT_THROW(Planner{c}, InvalidInputError);
}

TEST(Planner, TwoJobsInParallelThreadsGiveTheSequentialResults) {
  const PlateJob near = plate_job(0.40, 0.10);
  const PlateJob far = plate_job(0.45, 0.05, 0.12, 0.16);
  const Planner a(near.config), b(far.config);
  const PlanResult a_alone = a.plan(near.vertices, near.faces);
  const PlanResult b_alone = b.plan(far.vertices, far.faces);
  PlanResult a_threaded, b_threaded;
  std::thread ta([&] { a_threaded = a.plan(near.vertices, near.faces); });
  std::thread tb([&] { b_threaded = b.plan(far.vertices, far.faces); });
  ta.join();
  tb.join();
  ASSERT_TRUE(a_alone.feasible) << a_alone.reason;
  ASSERT_TRUE(b_alone.feasible) << b_alone.reason;
  expect_same(a_alone, a_threaded);
  expect_same(b_alone, b_threaded);
}

TEST(Planner, CancelStopsThePlan) {
  const PlateJob job = plate_job(0.40, 0.10);
  std::atomic<bool> cancel{true};
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces, {}, &cancel);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.reason, "cancelled");
}

}  // namespace
}  // namespace freecover::test
