// solve_ik: round trips of fk in all three modes from nearby seeds, the branch nearest the seed,
// joint limits (reached around from far seeds, chain steps next to them), failures as results and
// bad input as errors.
#include <freecover/error.hpp>
#include <freecover/robot/ik.hpp>

#include "robot/robot_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace freecover {
namespace {

using test::random_configuration;
using test::rotation_angle;

// A spray nozzle: 10 cm out along the flange z, turned about it.
Eigen::Isometry3d nozzle() {
  return Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
}

double z_angle(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::acos(std::clamp(a.linear().col(2).dot(b.linear().col(2)), -1.0, 1.0));
}

Eigen::VectorXd noisy(const Eigen::VectorXd& q, double amplitude, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  Eigen::VectorXd out = q;
  for (Eigen::Index i = 0; i < out.size(); ++i) out[i] += u(rng);
  return out;
}

struct ModeCase {
  IkMode mode;
  double cone_angle;  // rad
  double tilt;        // rad: the target's z is tilted this much away from fk(q_true)'s
};

class IkRoundTrip : public testing::TestWithParam<ModeCase> {};

TEST_P(IkRoundTrip, ReachesTheTargetNearTheSeed) {
  const ModeCase c = GetParam();
  const RobotModel robot = RobotModel::builtin("panda");
  IkOptions options;
  options.mode = c.mode;
  options.cone_angle = c.cone_angle;
  options.tool = nozzle();
  std::mt19937 rng(21);
  for (int sample = 0; sample < 100; ++sample) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng, 0.2);
    const Eigen::Isometry3d target = robot.fk(q_true) * options.tool * Eigen::AngleAxisd(c.tilt, Eigen::Vector3d::UnitX());
    const Eigen::VectorXd seed = noisy(q_true, 0.05, rng);
    const IkResult result = solve_ik(robot, target, seed, options);
    ASSERT_TRUE(result.success) << "sample " << sample << ": " << result.reason;
    EXPECT_TRUE(result.reason.empty());
    EXPECT_TRUE(robot.within_limits(result.q));

    const Eigen::Isometry3d reached = robot.fk(result.q) * options.tool;
    EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-7);
    EXPECT_NEAR(result.position_error, (reached.translation() - target.translation()).norm(), 1e-12);
    switch (c.mode) {
      case IkMode::Full: EXPECT_LT(rotation_angle(reached.linear(), target.linear()), 1e-6); break;
      case IkMode::FreeToolZ: EXPECT_LT(z_angle(reached, target), 1e-6); break;
      case IkMode::ToolZCone: EXPECT_LT(z_angle(reached, target), c.cone_angle + 1e-6); break;
    }
    // q_true solves the task too (for ToolZCone within the cone): the answer is the solution nearest
    // the seed, so it is no farther from the seed than q_true (up to the second-order error of
    // stopping when the pull toward the seed falls below 1e-6 rad).
    EXPECT_LE((result.q - seed).norm(), (q_true - seed).norm() + 1e-4) << "sample " << sample;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, IkRoundTrip,
                         testing::Values(ModeCase{IkMode::Full, 0.0, 0.0}, ModeCase{IkMode::FreeToolZ, 0.0, 0.0},
                                         ModeCase{IkMode::ToolZCone, 0.1, 0.05},
                                         ModeCase{IkMode::ToolZCone, 0.1, 0.0}));

TEST(Ik, ConeModeTiltsTheToolOnlyToTheConeBoundary) {
  const RobotModel robot = RobotModel::builtin("panda");
  IkOptions options;
  options.mode = IkMode::ToolZCone;
  options.cone_angle = 0.1;
  std::mt19937 rng(4);
  for (int sample = 0; sample < 30; ++sample) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng, 0.3);
    const Eigen::Isometry3d start = robot.fk(q_true);
    // 0.15 rad: the tool must tilt 0.05 rad toward the target to enter the 0.1 rad cone.
    const Eigen::Isometry3d target = start * Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitY());
    const IkResult result = solve_ik(robot, target, q_true, options);
    ASSERT_TRUE(result.success) << result.reason;
    const Eigen::Isometry3d reached = robot.fk(result.q);
    EXPECT_LT(z_angle(reached, target), 0.1 + 1e-6);
    EXPECT_GT(z_angle(reached, target), 0.1 - 1e-3);  // the nearest solution stays on the boundary
    EXPECT_LT(result.orientation_error, 1e-6);
  }
}

TEST(Ik, AnswerIsTheBranchOfTheSeed) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::mt19937 rng(8);
  int other_branches = 0;
  for (int sample = 0; sample < 40; ++sample) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng, 0.3);
    const Eigen::Isometry3d target = robot.fk(q_true);
    const Eigen::VectorXd seed = noisy(q_true, 0.05, rng);
    const IkResult near = solve_ik(robot, target, seed, {});
    ASSERT_TRUE(near.success) << near.reason;
    // Another solution of the same pose, reached from a seed in another part of the joint space.
    const IkResult far = solve_ik(robot, target, random_configuration(robot, rng, 0.3), {});
    if (!far.success || (far.q - near.q).norm() < 0.1) continue;
    ++other_branches;
    EXPECT_LT((near.q - seed).norm(), (far.q - seed).norm());
    EXPECT_LT((near.q - q_true).norm(), 0.15);
  }
  EXPECT_GT(other_branches, 10);
}

TEST(Ik, PathSeededFromThePreviousAnswerMovesSmoothly) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::VectorXd ready = (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
  IkOptions options;
  options.mode = IkMode::FreeToolZ;
  options.tool = nozzle();
  const Eigen::Isometry3d start = robot.fk(ready) * options.tool;
  Eigen::VectorXd q = ready;
  for (int step = 1; step <= 200; ++step) {  // 20 cm along base y in 1 mm steps
    Eigen::Isometry3d target = start;
    target.translation().y() += 0.001 * step;
    const IkResult result = solve_ik(robot, target, q, options);
    ASSERT_TRUE(result.success) << "step " << step << ": " << result.reason;
    EXPECT_LT((result.q - q).cwiseAbs().maxCoeff(), 0.01) << "step " << step;
    q = result.q;
  }
}

TEST(Ik, StaysWithinJointLimits) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::mt19937 rng(13);
  int failures = 0;
  for (int sample = 0; sample < 60; ++sample) {
    // Targets anywhere in the workspace from an unrelated seed: some fail, none leaves the limits.
    const Eigen::Isometry3d target = robot.fk(random_configuration(robot, rng));
    const IkResult result = solve_ik(robot, target, random_configuration(robot, rng), {});
    EXPECT_TRUE(robot.within_limits(result.q)) << result.q.transpose();
    if (!result.success) {
      ++failures;
      EXPECT_FALSE(result.reason.empty());
    }
  }
  EXPECT_LT(failures, 60);
}

// The planner's TCP: 10 cm out along the flange z.
IkOptions planner_options(IkMode mode) {
  IkOptions options;
  options.mode = mode;
  options.tool = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1));
  return options;
}

class IkFromFarSeeds : public testing::TestWithParam<IkMode> {};

TEST_P(IkFromFarSeeds, ReachesAroundJointLimits) {
  // Reachable targets anywhere in the workspace from unrelated seeds. A single descent pins joints
  // at their limits on about half of them; restarting with the pinned joints at mid-range reaches
  // most of the rest.
  const RobotModel robot = RobotModel::builtin("panda");
  const IkOptions options = planner_options(GetParam());
  IkOptions single = options;
  single.restarts = 0;
  std::mt19937 rng(23);
  int solved = 0, solved_single = 0;
  const int samples = 200;
  for (int sample = 0; sample < samples; ++sample) {
    const Eigen::Isometry3d target = robot.fk(random_configuration(robot, rng)) * options.tool;
    const Eigen::VectorXd seed = random_configuration(robot, rng);
    const IkResult result = solve_ik(robot, target, seed, options);
    EXPECT_TRUE(robot.within_limits(result.q));
    solved += result.success ? 1 : 0;
    solved_single += solve_ik(robot, target, seed, single).success ? 1 : 0;
  }
  EXPECT_GE(solved, 80 * samples / 100);  // 174 (Full) and 184 (FreeToolZ); the old solver: 89 and 101
  EXPECT_GT(solved, solved_single);
}

INSTANTIATE_TEST_SUITE_P(Modes, IkFromFarSeeds, testing::Values(IkMode::Full, IkMode::FreeToolZ));

TEST(Ik, RestartsOnlyAfterTheDescentFromTheSeedFails) {
  // From a seed next to a solution the answer is the same with or without restarts.
  const RobotModel robot = RobotModel::builtin("panda");
  const IkOptions options = planner_options(IkMode::Full);
  IkOptions single = options;
  single.restarts = 0;
  std::mt19937 rng(29);
  for (int sample = 0; sample < 50; ++sample) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng);
    const Eigen::Isometry3d target = robot.fk(q_true) * options.tool;
    const Eigen::VectorXd seed = noisy(q_true, 0.02, rng);
    const IkResult local = solve_ik(robot, target, seed, single);
    if (!local.success) continue;
    EXPECT_EQ(solve_ik(robot, target, seed, options).q, local.q) << "sample " << sample;
  }
}

// A configuration with one random joint within 10 deg of one of its limits, the others uniform.
Eigen::VectorXd near_limit(const RobotModel& robot, std::mt19937& rng) {
  Eigen::VectorXd q = random_configuration(robot, rng);
  const int joint = std::uniform_int_distribution<int>(0, robot.dof() - 1)(rng);
  const double inset = std::uniform_real_distribution<double>(0.0, 0.1745)(rng);  // 10 deg
  q[joint] = std::bernoulli_distribution(0.5)(rng) ? robot.limits().lower[joint] + inset
                                                   : robot.limits().upper[joint] - inset;
  return q;
}

TEST(Ik, ChainStepNextToAJointLimitStaysNearTheSeed) {
  // A path step of 1 cm and 0.02 rad from q* near a joint limit, seeded from q*. Where solving it in
  // 20 sub-steps (tracking the solution set from q*) stays within 0.35 rad of q*, the direct call
  // must find that nearby solution, not slide along the self-motion.
  const RobotModel robot = RobotModel::builtin("panda");
  const IkOptions options = planner_options(IkMode::FreeToolZ);
  std::mt19937 rng(37);
  std::normal_distribution<double> normal;
  int nearby = 0;
  for (int sample = 0; sample < 150; ++sample) {
    const Eigen::VectorXd q_star = near_limit(robot, rng);
    const Eigen::Vector3d move = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized() * 0.01;
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Isometry3d start = robot.fk(q_star) * options.tool;
    Eigen::VectorXd tracked = q_star;
    bool tracked_ok = true;
    for (int k = 1; k <= 20 && tracked_ok; ++k) {
      Eigen::Isometry3d sub = start * Eigen::AngleAxisd(0.02 * k / 20.0, axis);
      sub.translation() += move * (k / 20.0);
      const IkResult r = solve_ik(robot, sub, tracked, options);
      tracked_ok = r.success;
      tracked = r.q;
    }
    const double tracked_jump = (tracked - q_star).cwiseAbs().maxCoeff();
    if (!tracked_ok || tracked_jump > 0.35) continue;
    ++nearby;
    Eigen::Isometry3d target = start * Eigen::AngleAxisd(0.02, axis);
    target.translation() += move;
    const IkResult result = solve_ik(robot, target, q_star, options);
    ASSERT_TRUE(result.success) << "sample " << sample << ": " << result.reason;
    EXPECT_LT((result.q - q_star).cwiseAbs().maxCoeff(), tracked_jump + 0.05) << "sample " << sample;
  }
  EXPECT_GT(nearby, 120);
}

// A planar two-link arm (links 0.5 m and 0.4 m, about z) whose elbow stops at 2.0 rad.
const char* kPlanarArm = R"(<robot name="planar">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="hand"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="2.0" velocity="1" effort="1"/></joint>
  <joint name="wrist" type="fixed"><parent link="fore"/><child link="hand"/><origin xyz="0.4 0 0" rpy="0 0 0"/></joint>
</robot>)";

TEST(Ik, TargetBeyondAJointLimitFailsWithTheJoint) {
  const RobotModel robot = RobotModel::from_urdf_string(kPlanarArm, "base", "hand");
  const Eigen::Isometry3d beyond = robot.fk(Eigen::Vector2d(0.3, 2.5));  // elbow past its 2.0 rad stop
  const IkResult result = solve_ik(robot, beyond, Eigen::Vector2d(0.3, 1.9), {});
  EXPECT_FALSE(result.success);
  EXPECT_NE(result.reason.find("joint limits: elbow at its upper limit"), std::string::npos) << result.reason;
  EXPECT_DOUBLE_EQ(result.q[1], 2.0);
  EXPECT_TRUE(robot.within_limits(result.q));
  // Within the limits the same arm solves.
  const Eigen::Isometry3d inside = robot.fk(Eigen::Vector2d(0.3, 1.5));
  EXPECT_TRUE(solve_ik(robot, inside, Eigen::Vector2d(0.35, 1.4), {}).success);
}

TEST(Ik, UnreachableTargetIsAResultWithAReason) {
  const RobotModel robot = RobotModel::builtin("panda");
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() << 2.0, 0, 0.5;  // the Panda reaches about 0.85 m
  const Eigen::VectorXd seed = (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
  const IkResult result = solve_ik(robot, target, seed, {});
  EXPECT_FALSE(result.success);
  EXPECT_GT(result.position_error, 1.0);
  EXPECT_NE(result.reason.find("mm"), std::string::npos) << result.reason;
  EXPECT_TRUE(robot.within_limits(result.q));
  EXPECT_LE(result.iterations, 100 * (1 + IkOptions{}.restarts));  // per descent
}

// Stage B's continuation relies on this: the pull toward the posture starts once the pose is met, so a
// descent that never meets it is the same whatever the posture (it skips the second posture then).
TEST(Ik, FailedDescentDoesNotDependOnThePosture) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::VectorXd seed = (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
  const Eigen::VectorXd other = (Eigen::VectorXd(7) << 0.8, -0.2, -0.9, -1.2, 1.5, 2.9, -1.0).finished();
  Eigen::Isometry3d far = robot.fk(seed);
  far.translation() += Eigen::Vector3d(0.6, 0.3, -0.2);  // beyond the arm's reach from there
  Eigen::Isometry3d near = robot.fk(seed);
  near.translation() += Eigen::Vector3d(0.05, 0.02, 0.0);
  for (const IkMode mode : {IkMode::FreeToolZ, IkMode::ToolZCone}) {
    for (const int restarts : {0, 2}) {
      IkOptions options;
      options.mode = mode;
      options.cone_angle = 0.1;
      options.tool = nozzle();
      options.max_iterations = 40;
      options.restarts = restarts;
      options.posture = seed;
      const IkResult a = solve_ik(robot, far * nozzle(), seed, options);
      options.posture = other;
      const IkResult b = solve_ik(robot, far * nozzle(), seed, options);
      ASSERT_FALSE(a.success);
      ASSERT_FALSE(b.success);
      EXPECT_TRUE(a.q == b.q) << a.q.transpose() << " | " << b.q.transpose();
      EXPECT_EQ(a.iterations, b.iterations);
      EXPECT_EQ(a.position_error, b.position_error);
      EXPECT_EQ(a.orientation_error, b.orientation_error);
      EXPECT_EQ(a.reason, b.reason);
      // Once the pose is met the posture does matter: the answers move apart along the self-motion.
      options.posture = seed;
      const IkResult c = solve_ik(robot, near * nozzle(), seed, options);
      options.posture = other;
      const IkResult d = solve_ik(robot, near * nozzle(), seed, options);
      ASSERT_TRUE(c.success && d.success) << c.reason << " | " << d.reason;
      EXPECT_GT((c.q - d.q).cwiseAbs().maxCoeff(), 1e-3);
    }
  }
}

TEST(Ik, StalledDescentStopsEarlyWithTheSameFailure) {
  // The planar arm's elbow held at its stop: the residual settles, and the descent ends there.
  const RobotModel robot = RobotModel::from_urdf_string(kPlanarArm, "base", "hand");
  const Eigen::Isometry3d beyond = robot.fk(Eigen::Vector2d(0.3, 2.5));
  IkOptions options;
  options.restarts = 0;
  const IkResult full = solve_ik(robot, beyond, Eigen::Vector2d(0.3, 1.9), options);
  options.stall_steps = 8;
  const IkResult stopped = solve_ik(robot, beyond, Eigen::Vector2d(0.3, 1.9), options);
  ASSERT_FALSE(full.success);
  ASSERT_FALSE(stopped.success);
  EXPECT_LT(stopped.iterations, full.iterations);
  EXPECT_NE(stopped.reason.find("joint limits: elbow at its upper limit"), std::string::npos) << stopped.reason;
  EXPECT_DOUBLE_EQ(stopped.q[1], 2.0);
  // The same arm still solves a target within its limits.
  EXPECT_TRUE(solve_ik(robot, robot.fk(Eigen::Vector2d(0.3, 1.5)), Eigen::Vector2d(0.35, 1.4), options).success);
}

TEST(Ik, StallRuleKeepsEverySolutionOfTheFullDescent) {
  // Stage B's local steps (40 iterations, no restart) from a configuration near a joint limit to a pose
  // 1-5 cm and up to 0.2 rad away, and from unrelated seeds: a call that succeeds running all iterations
  // succeeds with stall_steps too, with the same answer (the rule acts only before the pose is met); one
  // that fails fails again, in no more iterations, and some in fewer.
  const RobotModel robot = RobotModel::builtin("panda");
  IkOptions full = planner_options(IkMode::FreeToolZ);
  full.max_iterations = 40;
  full.restarts = 0;
  IkOptions stalling = full;
  stalling.stall_steps = 8;
  std::mt19937 rng(41);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> share(0.0, 1.0);
  int solved = 0, failed = 0, shortened = 0;
  for (int sample = 0; sample < 400; ++sample) {
    const Eigen::VectorXd q_star = near_limit(robot, rng);
    const Eigen::Vector3d move = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized() * (0.01 + 0.04 * share(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    Eigen::Isometry3d target = robot.fk(q_star) * full.tool * Eigen::AngleAxisd(0.2 * share(rng), axis);
    target.translation() += move;
    const Eigen::VectorXd seed = sample % 4 == 3 ? random_configuration(robot, rng) : q_star;
    const IkResult a = solve_ik(robot, target, seed, full);
    const IkResult b = solve_ik(robot, target, seed, stalling);
    ASSERT_EQ(a.success, b.success) << "sample " << sample << ": " << a.reason << " | " << b.reason;
    if (a.success) {
      ++solved;
      EXPECT_TRUE(a.q == b.q) << "sample " << sample;
      continue;
    }
    ++failed;
    EXPECT_LE(b.iterations, a.iterations) << "sample " << sample;
    shortened += b.iterations < a.iterations ? 1 : 0;
  }
  EXPECT_GT(solved, 100);
  EXPECT_GT(failed, 20);
  EXPECT_GT(shortened, failed / 4);
}

TEST(Ik, SeedOutsideTheLimitsIsClampedNotRejected) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::VectorXd q_true = (Eigen::VectorXd(7) << 2.8, -0.5, 0.3, -1.5, 0.2, 1.2, 0.4).finished();
  Eigen::VectorXd seed = q_true;
  seed[0] = 3.0;  // beyond 2.8973
  const IkResult result = solve_ik(robot, robot.fk(q_true), seed, {});
  EXPECT_TRUE(result.success) << result.reason;
  EXPECT_TRUE(robot.within_limits(result.q));
}

TEST(Ik, BadInputThrows) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::Isometry3d target = robot.fk(Eigen::VectorXd::Constant(7, -0.5));
  EXPECT_THROW(solve_ik(robot, target, Eigen::VectorXd::Zero(6)), InvalidInputError);
  Eigen::VectorXd nan_seed = Eigen::VectorXd::Zero(7);
  nan_seed[1] = std::nan("");
  EXPECT_THROW(solve_ik(robot, target, nan_seed), InvalidInputError);
  Eigen::Isometry3d bad_target = target;
  bad_target.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(solve_ik(robot, bad_target, Eigen::VectorXd::Zero(7)), InvalidInputError);
  IkOptions cone;
  cone.mode = IkMode::ToolZCone;
  cone.cone_angle = -0.1;
  EXPECT_THROW(solve_ik(robot, target, Eigen::VectorXd::Zero(7), cone), InvalidInputError);
  IkOptions no_iterations;
  no_iterations.max_iterations = 0;
  EXPECT_THROW(solve_ik(robot, target, Eigen::VectorXd::Zero(7), no_iterations), InvalidInputError);
  IkOptions negative_restarts;
  negative_restarts.restarts = -1;
  EXPECT_THROW(solve_ik(robot, target, Eigen::VectorXd::Zero(7), negative_restarts), InvalidInputError);
  IkOptions negative_stall;
  negative_stall.stall_steps = -1;
  EXPECT_THROW(solve_ik(robot, target, Eigen::VectorXd::Zero(7), negative_stall), InvalidInputError);
  try {
    solve_ik(robot, target, Eigen::VectorXd::Zero(6));
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
}

TEST(Ik, NonRedundantChainSolvesToo) {
  // The Panda without joint 7's freedom: a 6-DOF sub-chain panda_link0 -> panda_link6.
  const RobotModel robot = RobotModel::from_urdf_file(std::string(FREECOVER_SOURCE_DIR) + "/data/robots/panda.urdf",
                                                      "panda_link0", "panda_link6");
  ASSERT_EQ(robot.dof(), 6);
  std::mt19937 rng(17);
  for (int sample = 0; sample < 30; ++sample) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng, 0.2);
    const IkResult result = solve_ik(robot, robot.fk(q_true), noisy(q_true, 0.05, rng), {});
    ASSERT_TRUE(result.success) << result.reason;
    // An isolated solution: the seed's branch is q_true, up to the pose tolerances (1e-7 m, 1e-6 rad)
    // magnified by the inverse Jacobian, which near the wrist singularity reaches ~100 rad/rad.
    EXPECT_LT((result.q - q_true).norm(), 1e-3);
  }
}

}  // namespace
}  // namespace freecover
