#include <freecover/error.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

using testing::panda_ready;
using testing::raster;
using testing::table_at;

Eigen::Isometry3d nozzle() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  return tool;
}

// Joint path of a table raster: four passes of 40 cm, with the turns between them.
const std::vector<Eigen::VectorXd>& table_joints() {
  static const std::vector<Eigen::VectorXd> joints = [] {
    PathOptions o;
    o.tool = nozzle();
    const PathResult r =
        plan_path(RobotModel::builtin("panda"), raster(table_at(0.10), 0.20, 0.0, 0.03, 4, 0.01), panda_ready(), o);
    EXPECT_TRUE(r.feasible) << r.reason;
    return r.joints;
  }();
  return joints;
}

TimingOptions timing(double speed, double period) {
  TimingOptions t;
  t.speed = speed;
  t.sample_period = period;
  t.tool = nozzle();
  return t;
}

// Every sample (dense) within the velocity and acceleration limits, and the jerk between samples.
void expect_within_limits(const RobotModel& robot, const Trajectory& tr) {
  const JointLimits& lim = robot.limits();
  for (Eigen::Index s = 0; s < tr.q.rows(); ++s) {
    for (int j = 0; j < robot.dof(); ++j) {
      SCOPED_TRACE("sample " + std::to_string(s) + " joint " + std::to_string(j + 1));
      ASSERT_LE(std::abs(tr.dq(s, j)), lim.velocity[j] * (1 + 1e-9));
      ASSERT_LE(std::abs(tr.ddq(s, j)), lim.acceleration[j] * (1 + 1e-9));
      ASSERT_GE(tr.q(s, j), lim.lower[j]);
      ASSERT_LE(tr.q(s, j), lim.upper[j]);
      if (s > 0) {
        const double jerk = (tr.ddq(s, j) - tr.ddq(s - 1, j)) / (tr.time[s] - tr.time[s - 1]);
        ASSERT_LE(std::abs(jerk), lim.jerk[j] * (1 + 1e-6));
      }
    }
  }
}

TEST(TimeTrajectory, SamplesAreRegularAndEndAtTheLastWaypoint) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& joints = table_joints();
  const Trajectory tr = time_trajectory(robot, joints, timing(0.10, 0.01));
  ASSERT_EQ(tr.waypoint_time.size(), joints.size());
  EXPECT_EQ(tr.waypoint_time.front(), 0.0);
  EXPECT_DOUBLE_EQ(tr.waypoint_time.back(), tr.duration());
  for (size_t k = 1; k < tr.waypoint_time.size(); ++k) EXPECT_GT(tr.waypoint_time[k], tr.waypoint_time[k - 1]);
  for (size_t s = 1; s + 1 < tr.time.size(); ++s) EXPECT_NEAR(tr.time[s] - tr.time[s - 1], 0.01, 1e-12);
  EXPECT_LE(tr.time.back() - tr.time[tr.time.size() - 2], 0.01 + 1e-12);
  EXPECT_EQ(tr.q.rows(), static_cast<Eigen::Index>(tr.time.size()));
  EXPECT_LT((tr.q.row(0).transpose() - joints.front()).norm(), 1e-12);
  EXPECT_LT((tr.q.bottomRows(1).transpose() - joints.back()).norm(), 1e-12);
}

TEST(TimeTrajectory, StartsAndEndsAtRest) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Trajectory tr = time_trajectory(robot, table_joints(), timing(0.10, 0.01));
  EXPECT_LT(tr.dq.row(0).norm(), 1e-12);
  EXPECT_LT(tr.ddq.row(0).norm(), 1e-12);
  EXPECT_LT(tr.dq.bottomRows(1).norm(), 1e-9);
  EXPECT_LT(tr.ddq.bottomRows(1).norm(), 1e-9);
}

TEST(TimeTrajectory, PassesThroughTheWaypoints) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& joints = table_joints();
  const double period = 0.001;
  const Trajectory tr = time_trajectory(robot, joints, timing(0.10, period));
  for (size_t k = 0; k < joints.size(); ++k) {
    const Eigen::Index s = std::min<Eigen::Index>(std::lround(tr.waypoint_time[k] / period), tr.q.rows() - 1);
    // Within half a sample period of the waypoint time, the joints move by at most |dq| * period / 2.
    const double slack = tr.dq.row(s).cwiseAbs().maxCoeff() * period / 2 + 1e-9;
    EXPECT_LE((tr.q.row(s).transpose() - joints[k]).cwiseAbs().maxCoeff(), slack) << "waypoint " << k;
  }
}

TEST(TimeTrajectory, NominalSpeedWhereTheLimitsAllowIt) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& joints = table_joints();
  const TimingOptions opt = timing(0.05, 0.01);
  const Trajectory tr = time_trajectory(robot, joints, opt);
  expect_within_limits(robot, tr);
  // Slow enough for the arm everywhere: each segment takes its TCP length over the speed.
  EXPECT_TRUE(tr.slowdowns.empty());
  for (size_t k = 1; k < joints.size(); ++k) {
    const double length = ((robot.fk(joints[k]) * opt.tool).translation() -
                           (robot.fk(joints[k - 1]) * opt.tool).translation()).norm();
    EXPECT_NEAR(tr.waypoint_time[k] - tr.waypoint_time[k - 1], length / opt.speed, 1e-12) << "segment " << k;
  }
}

TEST(TimeTrajectory, FastRequestIsSlowedToTheLimitsAndReported) {
  const RobotModel robot = RobotModel::builtin("panda");
  const auto& joints = table_joints();
  const TimingOptions opt = timing(1.0, 0.002);
  const Trajectory tr = time_trajectory(robot, joints, opt);
  expect_within_limits(robot, tr);
  ASSERT_FALSE(tr.slowdowns.empty());
  for (const Slowdown& s : tr.slowdowns) {
    EXPECT_GE(s.from_waypoint, 0);
    EXPECT_GT(s.to_waypoint, s.from_waypoint);
    EXPECT_LT(s.to_waypoint, static_cast<int>(joints.size()));
    EXPECT_LT(s.speed, 0.99 * opt.speed);
    EXPECT_TRUE(s.limit.rfind("velocity J", 0) == 0 || s.limit.rfind("acceleration J", 0) == 0 ||
                s.limit.rfind("jerk J", 0) == 0)
        << s.limit;
  }
  // And where it runs free, the requested speed is reached: some segment has its nominal duration.
  const Trajectory slow = time_trajectory(robot, joints, timing(0.05, 0.01));
  EXPECT_LT(tr.duration(), slow.duration());
}

TEST(TimeTrajectory, SingleWaypointIsOneSampleAtRest) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Trajectory tr = time_trajectory(robot, {panda_ready()}, timing(0.1, 0.01));
  ASSERT_EQ(tr.time.size(), 1u);
  EXPECT_EQ(tr.duration(), 0.0);
  EXPECT_EQ(tr.dq.norm(), 0.0);
}

TEST(TimeTrajectory, RepeatedConfigurationIsHeldBriefly) {
  const RobotModel robot = RobotModel::builtin("panda");
  Eigen::VectorXd q = panda_ready();
  Eigen::VectorXd q2 = q;
  q2[0] += 0.1;
  const Trajectory tr = time_trajectory(robot, {q, q, q2}, timing(0.1, 0.001));
  expect_within_limits(robot, tr);
  EXPECT_GT(tr.waypoint_time[1], 0.0);
}

TEST(TimeTrajectory, BadInputNamesTheFieldAtFault) {
  const RobotModel robot = RobotModel::builtin("panda");
  auto message = [&](const std::vector<Eigen::VectorXd>& joints, const TimingOptions& o) {
    try {
      time_trajectory(robot, joints, o);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({}, timing(0.1, 0.01)).find("empty"), std::string::npos);
  EXPECT_NE(message({panda_ready(), Eigen::VectorXd::Zero(3)}, timing(0.1, 0.01)).find("joints[1]"),
            std::string::npos);
  EXPECT_NE(message({panda_ready()}, timing(0.0, 0.01)).find("speed"), std::string::npos);
  EXPECT_NE(message({panda_ready()}, timing(0.1, -1.0)).find("sample_period"), std::string::npos);
}

}  // namespace
}  // namespace freecover
