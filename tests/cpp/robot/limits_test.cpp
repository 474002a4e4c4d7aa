// Joint limits of a third-party URDF arm: documented defaults (never inf) with a warning, limits
// replaced or scaled on a copy, and a timed trajectory that keeps every one of them on every sample.
#include <freecover/error.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/robot_model.hpp>

#include "robot/robot_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace freecover {
namespace {

// The Panda in franka_description / example-robot-data layout: no acceleration or jerk limits.
RobotModel third_party_panda() {
  return RobotModel::from_urdf_file(std::string(FREECOVER_SOURCE_DIR) + "/tests/data/robots/panda_third_party.urdf",
                                    "panda_link0", "panda_link8");
}

TEST(Limits, ThirdPartyPandaHasTheBuiltinKinematicsAndDefaultRates) {
  const RobotModel robot = third_party_panda();
  const RobotModel builtin = RobotModel::builtin("panda");
  std::mt19937 rng(3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = test::random_configuration(builtin, rng);
    EXPECT_TRUE(robot.fk(q).isApprox(builtin.fk(q), 1e-9));
  }
  const JointLimits& l = robot.limits();
  EXPECT_EQ(l.velocity, builtin.limits().velocity);
  for (int i = 0; i < robot.dof(); ++i) {
    EXPECT_DOUBLE_EQ(l.acceleration[i], kDefaultAccelerationPerVelocity * l.velocity[i]);
    EXPECT_DOUBLE_EQ(l.jerk[i], kDefaultJerkPerAcceleration * l.acceleration[i]);
    // Conservative: below the datasheet's figures for the same arm.
    EXPECT_LT(l.acceleration[i], builtin.limits().acceleration[i]);
    EXPECT_LT(l.jerk[i], builtin.limits().jerk[i]);
  }
  ASSERT_EQ(robot.limit_warnings().size(), 2u);
  EXPECT_NE(robot.limit_warnings()[0].find("acceleration limit in the URDF for panda_joint1, panda_joint2"),
            std::string::npos);
  EXPECT_NE(robot.limit_warnings()[1].find("jerk"), std::string::npos);
  EXPECT_TRUE(builtin.limit_warnings().empty());
}

TEST(Limits, WithLimitsReplacesOnACopyAndClearsTheDefaultsItGives) {
  const RobotModel robot = third_party_panda();
  JointLimits limits = robot.limits();
  limits.acceleration.setConstant(8.0);
  const RobotModel given = robot.with_limits(limits);
  EXPECT_EQ(given.limits().acceleration[3], 8.0);
  EXPECT_NE(robot.limits().acceleration[3], 8.0);
  ASSERT_EQ(given.limit_warnings().size(), 1u);  // jerk is still a default
  EXPECT_NE(given.limit_warnings()[0].find("jerk"), std::string::npos);
  limits.jerk[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(robot.with_limits(limits), InvalidInputError);  // never inf
  limits.jerk[2] = -1;
  EXPECT_THROW(robot.with_limits(limits), InvalidInputError);
}

TEST(Limits, ScaledLimitsKeepTheDefaultsMarked) {
  const RobotModel robot = third_party_panda();
  const RobotModel half = robot.with_scaled_limits(0.5, 0.25, 0.1);
  EXPECT_TRUE(half.limits().velocity.isApprox(0.5 * robot.limits().velocity));
  EXPECT_TRUE(half.limits().acceleration.isApprox(0.25 * robot.limits().acceleration));
  EXPECT_TRUE(half.limits().jerk.isApprox(0.1 * robot.limits().jerk));
  EXPECT_EQ(half.limits().lower, robot.limits().lower);
  EXPECT_EQ(half.limit_warnings().size(), 2u);
  EXPECT_THROW(robot.with_scaled_limits(0.0, 1, 1), InvalidInputError);
  EXPECT_THROW(robot.with_scaled_limits(1, std::nan(""), 1), InvalidInputError);
}

// A wavy joint path through the workspace: waypoints 1-3 cm apart at the TCP, like a coverage path.
std::vector<Eigen::VectorXd> wavy_path(const RobotModel& robot) {
  const Eigen::VectorXd ready = (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
  std::vector<Eigen::VectorXd> joints;
  for (int k = 0; k <= 120; ++k) {
    Eigen::VectorXd q = ready;
    for (int j = 0; j < robot.dof(); ++j) q[j] += 0.4 * std::sin(0.15 * k + j) * (k % 30 < 15 ? 1.0 : -0.5);
    joints.push_back(q);
  }
  return joints;
}

// Peak |dq|, |ddq| and |jerk| per joint over the samples; jerk from differences of the sampled ddq
// (a spline's jerk is piecewise constant, so a difference quotient never exceeds its peak).
struct SampledPeaks {
  Eigen::VectorXd velocity, acceleration, jerk;
};

SampledPeaks sampled_peaks(const Trajectory& tr) {
  SampledPeaks p{tr.dq.cwiseAbs().colwise().maxCoeff(), tr.ddq.cwiseAbs().colwise().maxCoeff(),
                 Eigen::VectorXd::Zero(tr.q.cols())};
  for (Eigen::Index i = 0; i + 1 < tr.q.rows(); ++i) {
    const double dt = tr.time[static_cast<size_t>(i + 1)] - tr.time[static_cast<size_t>(i)];
    if (dt < 1e-6) continue;
    p.jerk = p.jerk.cwiseMax(((tr.ddq.row(i + 1) - tr.ddq.row(i)).cwiseAbs() / dt).transpose());
  }
  return p;
}

void expect_within(const Eigen::VectorXd& peak, const Eigen::VectorXd& limit, const char* what) {
  for (Eigen::Index j = 0; j < peak.size(); ++j)
    EXPECT_LE(peak[j], limit[j] * (1 + 1e-9)) << what << " J" << j + 1;
}

TEST(Limits, TimedTrajectoryKeepsTheDefaultAndTheScaledLimitsOnEverySample) {
  const RobotModel defaults = third_party_panda();
  for (const RobotModel& robot : {defaults, defaults.with_scaled_limits(0.5, 0.5, 0.5)}) {
    TimingOptions timing;
    timing.speed = 0.5;  // fast enough that the rate limits bind
    const Trajectory tr = time_trajectory(robot, wavy_path(robot), {}, timing);
    const SampledPeaks peaks = sampled_peaks(tr);
    expect_within(peaks.velocity, robot.limits().velocity, "velocity");
    expect_within(peaks.acceleration, robot.limits().acceleration, "acceleration");
    expect_within(peaks.jerk, robot.limits().jerk, "jerk");
    // And they bind: the trajectory uses at least half of some joint's acceleration or jerk.
    EXPECT_GT(std::max((peaks.acceleration.array() / robot.limits().acceleration.array()).maxCoeff(),
                       (peaks.jerk.array() / robot.limits().jerk.array()).maxCoeff()),
              0.5);
  }
}

}  // namespace
}  // namespace freecover
