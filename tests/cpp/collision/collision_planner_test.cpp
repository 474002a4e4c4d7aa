// Collisions inside the whole plan: Stage B's hook, the check of every timed sample, the config round trip.
#include "planner/planner_scene.hpp"

#include <freecover/collision/collision_world.hpp>
#include <freecover/config_io.hpp>
#include <freecover/robot/ik.hpp>

#include <gtest/gtest.h>

namespace freecover {
namespace {

using test::plate_job;
using test::PlateJob;

CollisionBody box(const std::string& name, const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  CollisionBody b{name, CollisionShape::make_box(size), Eigen::Isometry3d::Identity()};
  b.pose.translation() = centre;
  return b;
}

/// The plate job with the job file's default tool body: a 20 mm x 100 mm cylinder out of the flange.
PlateJob plate_with_tool() {
  PlateJob job = plate_job(0.40, 0.10);
  job.config.collision.tool_body = CollisionBody{"tool", CollisionShape::make_cylinder(0.02, 0.10), Eigen::Isometry3d::Identity()};
  job.config.collision.tool_body->pose.translation() = Eigen::Vector3d(0, 0, 0.05);
  return job;
}

TEST(CollisionPlanner, AFarObstacleChangesNothing) {
  PlateJob job = plate_with_tool();
  const PlanResult plain = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(plain.feasible) << plain.failed_stage << ": " << plain.reason;
  EXPECT_GT(plain.collision_margin, 0.0);
  EXPECT_TRUE(plain.timings_s.count("collision"));
  job.config.collision.obstacles.push_back(box("far_box", {0.3, 0.3, 0.3}, {-1.5, 1.5, 0.2}));
  const PlanResult far = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(far.feasible) << far.reason;
  ASSERT_EQ(far.path.joints.size(), plain.path.joints.size());
  for (size_t i = 0; i < far.path.joints.size(); ++i) EXPECT_EQ(far.path.joints[i], plain.path.joints[i]) << i;
  EXPECT_EQ(far.trajectory.time, plain.trajectory.time);
  EXPECT_EQ(far.trajectory.q, plain.trajectory.q);
}

TEST(CollisionPlanner, ATableAcrossTheArmsWayMakesThePlanInfeasibleNamingTableAndLink) {
  PlateJob job = plate_with_tool();
  // A table top 40 mm above the TCP's height over the plate: the tool cannot reach below it.
  job.config.collision.obstacles.push_back(box("table", {0.8, 1.0, 0.02}, {0.5, 0.0, 0.25}));
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_FALSE(r.feasible);
  EXPECT_NE(r.reason.find("table"), std::string::npos) << r.reason;
  EXPECT_EQ(r.collision.check.body_b, "table") << r.reason;
  const std::string& a = r.collision.check.body_a;
  EXPECT_TRUE(a == "tool" || a.rfind("panda_link", 0) == 0) << a;
  EXPECT_NE(r.reason.find(a), std::string::npos) << r.reason;
  // With collision checking off the same job plans straight through the table.
  job.config.collision.enabled = false;
  const PlanResult blind = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(blind.feasible) << blind.reason;
  EXPECT_EQ(blind.collision_margin, 0.0);
}

TEST(CollisionPlanner, EveryTimedSampleOfAFeasiblePlanKeepsItsDistance) {
  PlateJob job = plate_with_tool();
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(r.feasible) << r.reason;
  Vertices world_v(job.vertices.rows(), 3);
  for (Eigen::Index i = 0; i < job.vertices.rows(); ++i)
    world_v.row(i) = (job.config.mesh_pose * Eigen::Vector3d(job.vertices.row(i).transpose())).transpose();
  const CollisionWorld world(job.config.robot, world_v, job.faces, job.config.collision);
  for (Eigen::Index k = 0; k < r.trajectory.q.rows(); k += 7) {
    const CollisionCheck c = world.closest(r.trajectory.q.row(k).transpose());
    EXPECT_GE(c.distance, c.threshold) << k << " " << c.body_a << " " << c.body_b;
  }
}

// The hook the feasibility search relies on: a collision rejects a configuration (the cell is unreachable
// in that posture) while another posture over the same cell still passes.
TEST(CollisionPlanner, ACollisionRejectsOnePostureAndLeavesAnotherOverTheSameCell) {
  test::PlateScene scene(test::horizontal(0.40, 0.10), 0.16, 0.12, 0.02);
  const RobotModel& robot = scene.robot;
  // Posture A: over the plate's middle, tool straight down, elbow up (IK from the ready pose).
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = Eigen::AngleAxisd(test::kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  target.translation() = Eigen::Vector3d(0.48, 0.0, 0.20);
  IkOptions ik;
  ik.tool = scene.tool;
  ik.mode = IkMode::FreeToolZ;
  const IkResult a = solve_ik(robot, target, test::ready_configuration(), ik);
  ASSERT_TRUE(a.success) << a.reason;
  ASSERT_TRUE(scene.constraints->check(a.q).ok());
  // Posture B: the same TCP and approach vector, the wrist rolled 2 rad about the tool axis (a nozzle is
  // symmetric): panda_link7's side housing swings about 0.1 m away.
  Eigen::VectorXd b = a.q;
  b[6] += 2.0;
  ASSERT_TRUE(robot.within_limits(b));
  const auto bodies = builtin_collision_bodies(robot);
  const auto& link7 = bodies.back();  // panda_link7#1, the side housing
  ASSERT_EQ(link7.second.name, "panda_link7#1");
  const Eigen::Vector3d side_a = (robot.joint_frames(a.q)[6] * link7.second.pose).translation();
  const Eigen::Vector3d side_b = (robot.joint_frames(b)[6] * link7.second.pose).translation();
  ASSERT_GT((side_a - side_b).norm(), 0.09);
  // A post of the cell's frame just beyond A's wrist housing (0.105 m from the wrist axis).
  const Eigen::Vector3d post = robot.joint_frames(a.q)[6] * link7.second.pose * Eigen::Vector3d(0, 0, 0.045);
  CollisionOptions o;
  o.obstacles.push_back(box("post", {0.02, 0.02, 0.02}, post));
  const CollisionWorld world(robot, scene.mesh->vertices(), scene.mesh->faces(), o);
  scene.constraints->set_collision_world(&world);
  EXPECT_EQ(scene.constraints->check(a.q).violation, ConstraintViolation::Collision);
  const ConstraintCheck ok_b = scene.constraints->check(b);
  EXPECT_TRUE(ok_b.ok()) << to_string(ok_b.violation);
  EXPECT_EQ(ok_b.cell, scene.constraints->check(a.q).cell);  // the same cell, reached in posture B
}

/// The job's part in the world frame (what the planner's collision world holds).
Vertices world_vertices(const PlateJob& job) {
  Vertices v(job.vertices.rows(), 3);
  for (Eigen::Index i = 0; i < job.vertices.rows(); ++i)
    v.row(i) = (job.config.mesh_pose * Eigen::Vector3d(job.vertices.row(i).transpose())).transpose();
  return v;
}

// Stage B's first posture over a cell collides (a post stands where its wrist housing is): the search rolls
// the wrist about the tool axis and plans, and no timed sample comes nearer than its threshold.
TEST(CollisionPlanner, WhereTheFirstPostureHitsAPostTheSearchRollsTheWristAndPlans) {
  PlateJob job = plate_with_tool();
  const RobotModel& robot = job.config.robot;
  const PlanResult plain = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(plain.feasible) << plain.reason;
  const int cell = plain.feasibility.start_cell;
  const Eigen::VectorXd first = plain.feasibility.cell_q[static_cast<size_t>(cell)];
  const auto bodies = builtin_collision_bodies(robot);
  const CollisionBody& housing = bodies.back().second;  // panda_link7#1, 0.095 m from the wrist axis
  ASSERT_EQ(housing.name, "panda_link7#1");
  const Eigen::Vector3d post = robot.joint_frames(first)[6] * housing.pose * Eigen::Vector3d(0, 0, 0.045);
  job.config.collision.obstacles.push_back(box("post", {0.02, 0.02, 0.02}, post));
  const CollisionWorld world(robot, world_vertices(job), job.faces, job.config.collision);
  const Eigen::VectorXd step = Eigen::VectorXd::Constant(robot.dof(), job.config.feasibility.step);
  ASSERT_TRUE(world.check_motion(first, step).colliding);  // the first posture is no longer allowed
  const PlanResult r = Planner(job.config).plan(job.vertices, job.faces);
  ASSERT_TRUE(r.feasible) << r.failed_stage << ": " << r.reason;
  const Eigen::VectorXd& now = r.feasibility.cell_q[static_cast<size_t>(cell)];
  EXPECT_GT(std::abs(now[6] - first[6]), 0.2) << "the node over the post's cell is rolled";
  for (Eigen::Index k = 0; k < r.trajectory.q.rows(); k += 5) {
    const CollisionCheck c = world.closest(r.trajectory.q.row(k).transpose());
    EXPECT_GE(c.distance, c.threshold) << k << " " << c.body_a << " " << c.body_b;
  }
}

TEST(CollisionPlanner, TheConfigTextRoundTripsTheCollisionSettingsAndBodies) {
  PlateJob job = plate_with_tool();
  CollisionOptions& c = job.config.collision;
  c.clearance = 0.015;
  c.self = false;
  c.margin = 0.004;
  c.allowed_pairs = {{"panda_link5", "tool"}};
  c.package_dirs = {"/opt/robots"};
  c.urdf_dir = "/opt/robots/arm/urdf";
  c.obstacles.push_back(box("table", {1.2, 0.8, 0.05}, {0.6, 0, -0.025}));
  c.obstacles.push_back(CollisionBody{"wall", CollisionShape::make_mesh(job.vertices, job.faces), Eigen::Isometry3d::Identity()});
  const std::string text = config_to_text(job.config);
  const PlannerConfig back = config_from_text(text, "test.cfg");
  EXPECT_EQ(config_to_text(back), text);
  EXPECT_EQ(back.collision.obstacles.size(), 2u);
  EXPECT_EQ(back.collision.obstacles[1].shape.faces, job.faces);
  EXPECT_EQ(back.collision.tool_body->shape.kind, CollisionShape::Kind::Cylinder);
  EXPECT_FALSE(back.collision.self);
  EXPECT_THROW(config_from_text(text + "collision.obstacle x cone 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 1\n", "t"),
               InvalidInputError);
}

}  // namespace
}  // namespace freecover
