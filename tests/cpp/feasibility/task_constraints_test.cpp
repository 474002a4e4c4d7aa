#include "feasibility/plate_scene.hpp"

#include <freecover/error.hpp>

#include <gtest/gtest.h>

#include <random>

namespace freecover::test {
namespace {

/// A plate perpendicular to the approach vector of `q`, centred where the tool aims at distance
/// d + shift, tilted by `tilt` rad about the tool's x axis.
PlateScene plate_under_tool(const Eigen::VectorXd& q, double shift, double tilt) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::Isometry3d tcp = robot.fk(q) * nozzle();
  const Eigen::Vector3d aim = tcp.translation() + (0.10 + shift) * tcp.linear().col(2);
  // Plate frame: normal toward the tool = -a, tilted about tool x; plate x along tool y.
  const Eigen::Matrix3d tilted = Eigen::AngleAxisd(tilt, tcp.linear().col(0)).toRotationMatrix() * tcp.linear();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(2) = -tilted.col(2);
  pose.linear().col(0) = tilted.col(1);
  pose.linear().col(1) = pose.linear().col(2).cross(pose.linear().col(0));
  const double length = 0.2;
  pose.translation() = aim - pose.linear().col(0) * (length / 2);
  return PlateScene(pose, length, 0.2, 0.02);
}

TEST(TaskConstraints, PoseAboveThePlateAtTheOffsetIsFeasible) {
  const Eigen::VectorXd q = ready_configuration();
  const PlateScene scene = plate_under_tool(q, 0.0, 0.0);
  const ConstraintCheck c = scene.constraints->check(q);
  ASSERT_TRUE(c.ok()) << to_string(c.violation);
  EXPECT_NEAR(c.hit.distance, 0.10, 1e-9);
  EXPECT_NEAR(c.angle, 0.0, 1e-6);
  const Eigen::Vector3d aim = c.tcp.translation() + 0.10 * c.tcp.linear().col(2);
  EXPECT_NEAR((c.hit.point - aim).norm(), 0.0, 1e-9);
  ASSERT_GE(c.cell, 0);
  // p' lies in the cell the grid reports for it.
  const UvCell& cell = scene.grid->cell(c.cell);
  EXPECT_LE(std::abs(c.uv.x() - cell.uv.x()), 0.5 * scene.grid->du() + 1e-12);
  EXPECT_LE(std::abs(c.uv.y() - cell.uv.y()), 0.5 * scene.grid->dv() + 1e-12);
}

TEST(TaskConstraints, OffsetBandIsTheTolerance) {
  const Eigen::VectorXd q = ready_configuration();
  const double tol = plate_under_tool(q, 0, 0).constraints->offset_tolerance();
  EXPECT_TRUE(plate_under_tool(q, 0.9 * tol, 0).constraints->check(q).ok());
  EXPECT_TRUE(plate_under_tool(q, -0.9 * tol, 0).constraints->check(q).ok());
  EXPECT_EQ(plate_under_tool(q, 1.1 * tol, 0).constraints->check(q).violation, ConstraintViolation::NoSurfaceHit);
  EXPECT_EQ(plate_under_tool(q, -1.1 * tol, 0).constraints->check(q).violation, ConstraintViolation::Offset);
}

TEST(TaskConstraints, AngleBetweenApproachAndNormalIsLimited) {
  const Eigen::VectorXd q = ready_configuration();
  const double alpha = 10.0 * kPi / 180.0;
  const ConstraintCheck inside = plate_under_tool(q, 0, 0.8 * alpha).constraints->check(q);
  ASSERT_TRUE(inside.ok()) << to_string(inside.violation);
  EXPECT_NEAR(inside.angle, 0.8 * alpha, 1e-6);
  EXPECT_EQ(plate_under_tool(q, 0, 1.2 * alpha).constraints->check(q).violation, ConstraintViolation::Angle);
}

TEST(TaskConstraints, JointLimitsAndMissesAreReported) {
  const Eigen::VectorXd q = ready_configuration();
  const PlateScene scene = plate_under_tool(q, 0, 0);
  Eigen::VectorXd outside = q;
  outside[3] = scene.robot.limits().upper[3] + 0.01;
  EXPECT_EQ(scene.constraints->check(outside).violation, ConstraintViolation::JointLimits);
  Eigen::VectorXd away = q;
  away[0] += kPi / 2;  // the tool now points beside the plate
  EXPECT_EQ(scene.constraints->check(away).violation, ConstraintViolation::NoSurfaceHit);
  EXPECT_THROW(scene.constraints->check(Eigen::VectorXd::Zero(6)), InvalidInputError);
}

TEST(TaskConstraints, DerivedToleranceBoundsOneJointStep) {
  // The band must be at least half of what one step of one joint can move the TCP.
  const RobotModel robot = RobotModel::builtin("panda");
  const double step = kDefaultJointStep;
  const double tol = derived_offset_tolerance(robot, nozzle(), step);
  EXPECT_GT(tol, 0.002);
  EXPECT_LT(tol, 0.01);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const JointLimits& lim = robot.limits();
  double largest = 0.0;
  for (int sample = 0; sample < 500; ++sample) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = lim.lower[i] + unit(rng) * (lim.upper[i] - lim.lower[i]);
    const Eigen::Vector3d p = (robot.fk(q) * nozzle()).translation();
    for (int joint = 0; joint < 7; ++joint) {
      Eigen::VectorXd moved = q;
      moved[joint] += step;
      largest = std::max(largest, ((robot.fk(moved) * nozzle()).translation() - p).norm());
    }
  }
  EXPECT_LE(largest, 2 * tol);
  EXPECT_GT(largest, tol);  // and the bound is not loose by more than a factor of two
}

TEST(TaskConstraints, RejectsBadTasks) {
  const PlateScene scene(horizontal(0.4, 0.2), 0.2, 0.2, 0.02);
  TaskConstraints task = scene.task;
  task.offset = 0;
  EXPECT_THROW(TaskConstraintEvaluator(scene.robot, scene.tool, *scene.mesh, *scene.grid, 1, task),
               InvalidInputError);
  task = scene.task;
  task.max_angle = 2.0;
  EXPECT_THROW(TaskConstraintEvaluator(scene.robot, scene.tool, *scene.mesh, *scene.grid, 1, task),
               InvalidInputError);
  EXPECT_THROW(TaskConstraintEvaluator(scene.robot, scene.tool, *scene.mesh, *scene.grid, 0, scene.task),
               InvalidInputError);
  task = scene.task;
  task.offset_tolerance = 0.003;
  EXPECT_DOUBLE_EQ(TaskConstraintEvaluator(scene.robot, scene.tool, *scene.mesh, *scene.grid, 1, task).offset_tolerance(),
                   0.003);
}

}  // namespace
}  // namespace freecover::test
