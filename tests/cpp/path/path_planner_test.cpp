#include <freecover/error.hpp>
#include "geometry/angle.hpp"
#include <freecover/path/path_planner.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

using testing::arc_around_base;
using testing::cylinder_at;
using testing::panda_facing_wall;
using testing::panda_ready;
using testing::raster;
using testing::table_at;

using freecover::detail::kPi;
double deg(double d) { return d * kPi / 180.0; }

PathOptions nozzle_options() {
  PathOptions o;
  o.offset = 0.10;
  o.max_angle = deg(10);
  o.tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  return o;
}

/// A 21-waypoint line on the table (along y, 1 cm apart) whose waypoint `spike` has its normal
/// tilted by `tilt` toward +x: a sudden change of the approach that the arm cannot follow in one step.
std::vector<Waypoint> line_with_spike(double tilt, int spike = 10) {
  std::vector<Waypoint> w = raster(table_at(0.10), 0.10, 0.20, 0.03, 1, 0.01);
  w[spike].normal = Eigen::Vector3d(std::sin(tilt), 0, std::cos(tilt));
  return w;
}

double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

/// Everything a feasible result promises, waypoint by waypoint.
void expect_consistent(const RobotModel& robot, const std::vector<Waypoint>& waypoints, const PathOptions& o,
                       const PathResult& r) {
  ASSERT_TRUE(r.feasible) << r.reason;
  ASSERT_EQ(r.poses.size(), waypoints.size());
  ASSERT_EQ(r.joints.size(), waypoints.size());
  ASSERT_EQ(r.psi.size(), waypoints.size());
  EXPECT_EQ(r.failed_waypoint, -1);
  EXPECT_EQ(r.singularities_found, r.singularities_fixed);
  for (size_t i = 0; i < waypoints.size(); ++i) {
    SCOPED_TRACE("waypoint " + std::to_string(i));
    const Eigen::Isometry3d executed = robot.fk(r.joints[i]) * o.tool;
    EXPECT_LT((executed.translation() - r.poses[i].translation()).norm(), 1e-6);
    EXPECT_LT(rotation_angle(executed.linear(), r.poses[i].linear()), 1e-5);
    const Eigen::Vector3d a = r.poses[i].linear().col(2);
    EXPECT_NEAR(a.norm(), 1.0, 1e-12);
    EXPECT_LT((r.poses[i].translation() + o.offset * a - waypoints[i].point).norm(), 1e-12);  // eq. 17
    EXPECT_NEAR(r.psi[i], std::acos(std::clamp(-a.dot(waypoints[i].normal), -1.0, 1.0)), 1e-7);
    EXPECT_LE(r.psi[i], o.max_angle + 1e-12);
    EXPECT_TRUE(robot.within_limits(r.joints[i]));
    if (i > 0) EXPECT_LE((r.joints[i] - r.joints[i - 1]).cwiseAbs().maxCoeff(), o.max_joint_step);
  }
}

/// The least joint motion that produces the Cartesian step from pose i-1 to pose i (linearised).
Eigen::VectorXd least_joint_step(const RobotModel& robot, const Eigen::Isometry3d& tool, const Eigen::VectorXd& q,
                                 const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac = robot.jacobian(q);
  const Eigen::Vector3d lever = robot.fk(q).linear() * tool.translation();
  for (Eigen::Index j = 0; j < jac.cols(); ++j) jac.block<3, 1>(0, j) -= lever.cross(jac.block<3, 1>(3, j));
  const Eigen::AngleAxisd turn(to.linear() * from.linear().transpose());
  Eigen::Matrix<double, 6, 1> twist;
  twist << to.translation() - from.translation(), turn.angle() * turn.axis();
  return jac.completeOrthogonalDecomposition().solve(twist);
}

TEST(PlanPath, TableRasterIsFeasibleAndEveryPoseIsExecuted) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(table_at(0.10), 0.20, 0.0, 0.03, 10, 0.01);
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  expect_consistent(robot, w, o, r);
  EXPECT_EQ(r.singularities_found, 0);
  for (double psi : r.psi) EXPECT_EQ(psi, 0.0);  // nothing to smooth: a = -b exactly
}

TEST(PlanPath, JointStepsAreWhatTheCartesianStepNeeds) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(table_at(0.10), 0.20, 0.0, 0.03, 10, 0.01);
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  ASSERT_TRUE(r.feasible) << r.reason;
  for (size_t i = 1; i < w.size(); ++i) {
    const Eigen::VectorXd needed = least_joint_step(robot, o.tool, r.joints[i - 1], r.poses[i - 1], r.poses[i]);
    // The seeded IK moves along the least-norm direction up to the path's curvature.
    EXPECT_LE((r.joints[i] - r.joints[i - 1]).norm(), 1.1 * needed.norm() + 1e-6) << "waypoint " << i;
  }
}

TEST(PlanPath, MinimalChangeKeepsTheRollOnAPlane) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(table_at(0.10), 0.20, 0.0, 0.03, 4, 0.01);
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  ASSERT_TRUE(r.feasible) << r.reason;
  // The start pose already looks down: its x axis is kept everywhere.
  const Eigen::Vector3d start_x = (robot.fk(panda_ready()) * o.tool).linear().col(0);
  for (const Eigen::Isometry3d& pose : r.poses) EXPECT_LT((pose.linear().col(0) - start_x).norm(), 1e-9);
}

TEST(PlanPath, TravelDirectionPutsToolXAlongTheCurve) {
  const RobotModel robot = RobotModel::builtin("panda");
  PathOptions o = nozzle_options();
  o.roll = ToolRoll::TravelDirection;
  // One pass around the cylinder facing the arm: travel is horizontal and curved.
  const std::vector<Waypoint> w = raster(cylinder_at(0.65, 0.25), 0.15, 0.80, 0.03, 1, 0.01);
  const PathResult r = plan_path(robot, w, panda_facing_wall(), o);
  expect_consistent(robot, w, o, r);
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    const Eigen::Vector3d travel = (w[i + 1].point - w[i - 1].point).normalized();
    const Eigen::Vector3d x = r.poses[i].linear().col(0);
    EXPECT_GT(std::abs(x.dot(travel)), 1 - 1e-9) << "waypoint " << i;
    EXPECT_GT(x.dot(r.poses[i - 1].linear().col(0)), 0.99) << "waypoint " << i;  // no half turns
  }
}

TEST(PlanPath, RollIsFreedWhereJ7RunsIntoItsLimit) {
  // Turning around the base with the minimal-change roll holds tool x fixed in the world, so J7
  // turns against J1 and, starting 0.1 rad from its limit, reaches it (about waypoint 48): from
  // there the IK seeded from the previous configuration stops at J7's limit, a joint-limit
  // "singularity" that no smoothing of a vertical approach removes.
  // A symmetric tool may turn instead; the path must then stay continuous with nothing to smooth.
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = arc_around_base(1.4);
  const PathResult r = plan_path(robot, w, testing::panda_j7_near_limit(), o);
  expect_consistent(robot, w, o, r);
  EXPECT_EQ(r.singularities_found, 0);
  const Eigen::Vector3d x0 = r.poses.front().linear().col(0);
  size_t turned = 0;
  while (turned < w.size() && r.poses[turned].linear().col(0).dot(x0) > std::cos(deg(1))) ++turned;
  ASSERT_LT(turned, w.size()) << "the roll never left the minimal-change rule";
  EXPECT_GT(turned, 0u);
  // It turned only once J7 was at its limit (less the margin the path keeps inside it).
  EXPECT_GT(r.joints[turned - 1][6], robot.limits().upper[6] - 0.02);
}

TEST(PlanPath, CellSeedsOnAnotherBranchDoNotBreakTheNearestSolution) {
  // Seeds far along another branch must not pull a regular path off its own: the previous
  // configuration is tried first, the cell's only where it gives no regular segment.
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(table_at(0.10), 0.20, 0.0, 0.03, 4, 0.01);
  const PathResult plain = plan_path(robot, w, panda_ready(), o);
  ASSERT_TRUE(plain.feasible) << plain.reason;
  std::vector<Eigen::VectorXd> seeds(w.size());
  for (size_t i = 0; i < w.size(); ++i) {
    seeds[i] = plain.joints[i];
    seeds[i][0] += 2.0;  // J1 turned away: another, reachable-looking branch
  }
  seeds[3] = Eigen::VectorXd(3);  // the wrong size: ignored
  const PathResult seeded = plan_path(robot, w, panda_ready(), o, seeds);
  expect_consistent(robot, w, o, seeded);
  for (size_t i = 0; i < w.size(); ++i) EXPECT_TRUE(seeded.joints[i].isApprox(plain.joints[i], 1e-12)) << i;
}

TEST(PlanPath, CurvedRasterSingularitiesAreFixedWithinTheCone) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(cylinder_at(0.65, 0.25), 0.15, 0.75, 0.03, 8, 0.01);
  const PathResult r = plan_path(robot, w, panda_facing_wall(), o);
  expect_consistent(robot, w, o, r);
  for (const Singularity& s : r.singularities) EXPECT_TRUE(s.fixed);
}

TEST(PlanPath, ApproachSpikeIsDetectedAsAJointJumpAndSmoothedAway) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = line_with_spike(deg(20));
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  expect_consistent(robot, w, o, r);
  ASSERT_EQ(r.singularities.size(), 1u);
  EXPECT_EQ(r.singularities[0].waypoint, 10);
  EXPECT_EQ(r.singularities[0].kind, "joint_jump");
  EXPECT_TRUE(r.singularities[0].fixed);
  EXPECT_EQ(r.singularities_found, 1);
  EXPECT_EQ(r.singularities_fixed, 1);
  EXPECT_GT(r.psi[10], deg(5));  // the spike was tilted back toward its neighbours
  EXPECT_EQ(r.psi[9], 0.0);      // the flat neighbours before it did not need to move
}

TEST(PlanPath, JointLimitOnTheWayIsDetectedAndSmoothedAway) {
  const RobotModel panda = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = line_with_spike(deg(14));
  // Without limits in the way, find the joint that moves most into the spike, then put its limit
  // 70% of the way there: the spike itself is out of reach, a half-smoothed spike is not.
  const PathResult free = plan_path(panda, w, panda_ready(), o);
  ASSERT_TRUE(free.feasible) << free.reason;
  const Eigen::VectorXd step = free.joints[10] - free.joints[9];
  Eigen::Index joint = 0;
  step.cwiseAbs().maxCoeff(&joint);
  JointLimits limits = panda.limits();
  const double fence = free.joints[9][joint] + 0.7 * step[joint];
  (step[joint] > 0 ? limits.upper[joint] : limits.lower[joint]) = fence;
  RobotModel fenced = panda;
  fenced.set_limits(limits);

  const PathResult r = plan_path(fenced, w, panda_ready(), o);
  expect_consistent(fenced, w, o, r);
  ASSERT_FALSE(r.singularities.empty());
  EXPECT_EQ(r.singularities[0].waypoint, 10);
  EXPECT_EQ(r.singularities[0].kind, "joint_limit");
  EXPECT_GT(r.psi[10], 0.0);
}

TEST(PlanPath, CartesianSingularityIsDetectedByEquation18) {
  const RobotModel robot = RobotModel::builtin("panda");
  PathOptions o = nozzle_options();
  o.offset = 0.0;           // the TCP sits on the surface and turns about it
  o.max_joint_step = 10.0;  // let the big joint step through, so only eq. 18 can object
  o.max_angle = deg(35);
  o.max_smoothing_rounds = 0;
  const std::vector<Waypoint> w = line_with_spike(deg(40));
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.failed_waypoint, 10);
  ASSERT_EQ(r.singularities.size(), 1u);
  EXPECT_EQ(r.singularities[0].kind, "cartesian");

  o.max_smoothing_rounds = 20;
  const PathResult fixed = plan_path(robot, w, panda_ready(), o);
  expect_consistent(robot, w, o, fixed);
  EXPECT_GE(fixed.singularities_fixed, 1);
}

TEST(PlanPath, SpikeBeyondTheConeIsNoFeasibleSolutionAtThatWaypoint) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = line_with_spike(deg(40));
  const PathResult r = plan_path(robot, w, panda_ready(), o);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.failed_waypoint, 10);
  EXPECT_NE(r.reason.find("no feasible solution at waypoint 10"), std::string::npos) << r.reason;
  EXPECT_EQ(r.singularities_fixed, 0);
  EXPECT_GE(r.singularities_found, 1);
  EXPECT_FALSE(r.singularities.back().fixed);
  // The planned prefix is still consistent.
  ASSERT_EQ(r.joints.size(), 10u);
  for (size_t i = 0; i < r.joints.size(); ++i)
    EXPECT_LT(((robot.fk(r.joints[i]) * o.tool).translation() - r.poses[i].translation()).norm(), 1e-6);
}

TEST(PlanPath, UnreachableFirstWaypointFailsAtZero) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::vector<Waypoint> w = raster(table_at(0.10), 0.05, 0.0, 0.03, 1, 0.01);
  for (Waypoint& p : w) p.point.x() += 2.0;  // 2 m beyond the reach
  const PathResult r = plan_path(robot, w, panda_ready(), nozzle_options());
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.failed_waypoint, 0);
  EXPECT_TRUE(r.joints.empty());
  EXPECT_EQ(r.singularities_found, 1);
}

TEST(PlanPath, SameInputSameOutput) {
  const RobotModel robot = RobotModel::builtin("panda");
  const PathOptions o = nozzle_options();
  const std::vector<Waypoint> w = raster(cylinder_at(0.65, 0.25), 0.15, 0.75, 0.03, 3, 0.01);
  const PathResult a = plan_path(robot, w, panda_facing_wall(), o);
  const PathResult b = plan_path(robot, w, panda_facing_wall(), o);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t i = 0; i < a.joints.size(); ++i) EXPECT_EQ(a.joints[i], b.joints[i]);
  EXPECT_EQ(a.singularities_found, b.singularities_found);
}

TEST(PlanPath, BadInputNamesTheFieldAtFault) {
  const RobotModel robot = RobotModel::builtin("panda");
  const std::vector<Waypoint> w = raster(table_at(0.10), 0.05, 0.0, 0.03, 1, 0.01);
  auto message = [&](const std::vector<Waypoint>& path, const Eigen::VectorXd& q, const PathOptions& o) {
    try {
      plan_path(robot, path, q, o);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const PathOptions good = nozzle_options();
  EXPECT_NE(message({}, panda_ready(), good).find("empty"), std::string::npos);
  EXPECT_NE(message(w, Eigen::VectorXd::Zero(6), good).find("q_start"), std::string::npos);
  PathOptions bad = good;
  bad.max_angle = deg(95);
  EXPECT_NE(message(w, panda_ready(), bad).find("max_angle"), std::string::npos);
  bad = good;
  bad.epsilon = 0.0;
  EXPECT_NE(message(w, panda_ready(), bad).find("epsilon"), std::string::npos);
  bad = good;
  bad.smoothing_window = 0;
  EXPECT_NE(message(w, panda_ready(), bad).find("smoothing_window"), std::string::npos);
  std::vector<Waypoint> zero_normal = w;
  zero_normal[2].normal.setZero();
  EXPECT_NE(message(zero_normal, panda_ready(), good).find("waypoint 2"), std::string::npos);
}

TEST(ToolRoll, NamesRoundTrip) {
  for (ToolRoll roll : {ToolRoll::TravelDirection, ToolRoll::MinimalChange})
    EXPECT_EQ(tool_roll_from_string(to_string(roll)), roll);
  EXPECT_THROW(tool_roll_from_string("sideways"), InvalidInputError);
}

}  // namespace
}  // namespace freecover
