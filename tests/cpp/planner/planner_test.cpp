#include "planner/planner_scene.hpp"

#include <freecover/planner.hpp>

#include <gtest/gtest.h>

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
