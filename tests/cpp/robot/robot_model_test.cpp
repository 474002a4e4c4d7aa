// RobotModel: URDF conversion, builtin Pandas against an independent modified-DH model, Jacobian
// against finite differences, errors that name what is at fault.
#include <freecover/error.hpp>
#include "geometry/angle.hpp"
#include <freecover/robot/robot_model.hpp>

#include "robot/robot_test_util.hpp"
#include "robot/urdf_chain.hpp"

#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <thread>

namespace freecover {
namespace {

using test::random_configuration;
using test::rotation_angle;

using freecover::detail::kPi;

struct DhRow {
  double a, d, alpha;  // modified DH (Craig): RotX(alpha) TransX(a) RotZ(q) TransZ(d)
};

// The Panda's modified-DH table (panda.md); the last row is the fixed flange.
std::array<DhRow, 8> panda_dh(double d1, double d3, double a4, double a5, double d5, double a7) {
  return {{{0, d1, 0}, {0, 0, -kPi / 2}, {0, d3, kPi / 2}, {a4, 0, kPi / 2}, {a5, d5, -kPi / 2},
           {0, 0, kPi / 2}, {a7, 0, kPi / 2}, {0, 0.107, 0}}};
}
const std::array<DhRow, 8> kDatasheet = panda_dh(0.333, 0.316, 0.0825, -0.0825, 0.384, 0.088);
const std::array<DhRow, 8> kPaper = panda_dh(0.3, 0.3, 0.08, -0.08, 0.3, 0.08);

// Frames 1..7 and the flange of the DH model, written independently of the URDF code.
std::vector<Eigen::Isometry3d> dh_frames(const std::array<DhRow, 8>& table, const Eigen::VectorXd& q) {
  std::vector<Eigen::Isometry3d> frames;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const double theta = i < 7 ? q[static_cast<Eigen::Index>(i)] : 0.0;
    t = t * Eigen::AngleAxisd(table[i].alpha, Eigen::Vector3d::UnitX()) * Eigen::Translation3d(table[i].a, 0, 0) *
        Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, table[i].d);
    frames.push_back(t);
  }
  return frames;
}

void expect_pose_near(const Eigen::Isometry3d& actual, const Eigen::Isometry3d& expected, double tolerance) {
  EXPECT_LT((actual.translation() - expected.translation()).norm(), tolerance);
  EXPECT_LT((actual.linear() - expected.linear()).norm(), tolerance);
}

TEST(RobotModel, PandaAtZeroMatchesTheDatasheetCheck) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Eigen::Isometry3d flange = robot.fk(Eigen::VectorXd::Zero(7));
  EXPECT_LT((flange.translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm(), 1e-12);
  EXPECT_LT((flange.linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

TEST(RobotModel, BuiltinDescriptions) {
  EXPECT_EQ(RobotModel::builtin_names(), (std::vector<std::string>{"panda", "panda_paper"}));
  const RobotModel robot = RobotModel::builtin("panda");
  EXPECT_EQ(robot.name(), "panda");
  EXPECT_EQ(robot.base_link(), "panda_link0");
  EXPECT_EQ(robot.tip_link(), "panda_link8");
  ASSERT_EQ(robot.dof(), 7);
  EXPECT_EQ(robot.joint_names().front(), "panda_joint1");
  EXPECT_EQ(robot.joint_names().back(), "panda_joint7");
  const JointLimits& limits = robot.limits();
  EXPECT_DOUBLE_EQ(limits.lower[3], -3.0718);
  EXPECT_DOUBLE_EQ(limits.upper[3], -0.0698);
  EXPECT_DOUBLE_EQ(limits.upper[5], 3.7525);
  EXPECT_DOUBLE_EQ(limits.velocity[4], 2.61);
  EXPECT_DOUBLE_EQ(limits.acceleration[1], 7.5);
  EXPECT_DOUBLE_EQ(limits.jerk[6], 10000);
  EXPECT_EQ(RobotModel::builtin("panda_paper").name(), "panda_paper");
}

TEST(RobotModel, UnknownBuiltinNamesTheBuiltins) {
  try {
    RobotModel::builtin("ur5");
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("'ur5'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("panda_paper"), std::string::npos) << e.what();
  }
}

void expect_matches_dh(const RobotModel& robot, const std::array<DhRow, 8>& table) {
  std::mt19937 rng(7);
  for (int sample = 0; sample < 1000; ++sample) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    const std::vector<Eigen::Isometry3d> expected = dh_frames(table, q);
    const std::vector<Eigen::Isometry3d> frames = robot.joint_frames(q);
    ASSERT_EQ(frames.size(), 8u);
    for (std::size_t i = 0; i < frames.size(); ++i) expect_pose_near(frames[i], expected[i], 1e-9);
    expect_pose_near(robot.fk(q), expected.back(), 1e-9);
  }
}

TEST(RobotModel, PandaMatchesModifiedDh) { expect_matches_dh(RobotModel::builtin("panda"), kDatasheet); }

TEST(RobotModel, PandaPaperMatchesModifiedDh) {
  const RobotModel robot = RobotModel::builtin("panda_paper");
  expect_matches_dh(robot, kPaper);
  EXPECT_LT((robot.fk(Eigen::VectorXd::Zero(7)).translation() - Eigen::Vector3d(0.08, 0, 0.793)).norm(), 1e-12);
}

// Central differences of fk: linear rows from positions, angular rows from log(R+ R-^T) / 2h.
Eigen::Matrix<double, 6, Eigen::Dynamic> numeric_jacobian(const RobotModel& robot, const Eigen::VectorXd& q) {
  const double h = 1e-6;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    const Eigen::Isometry3d a = robot.fk(plus), b = robot.fk(minus);
    const Eigen::AngleAxisd turn(a.linear() * b.linear().transpose());
    jac.col(i) << (a.translation() - b.translation()) / (2 * h), turn.angle() * turn.axis() / (2 * h);
  }
  return jac;
}

TEST(RobotModel, JacobianMatchesFiniteDifferences) {
  for (const std::string& name : RobotModel::builtin_names()) {
    const RobotModel robot = RobotModel::builtin(name);
    std::mt19937 rng(11);
    for (int sample = 0; sample < 100; ++sample) {
      const Eigen::VectorXd q = random_configuration(robot, rng);
      const Eigen::Matrix<double, 6, Eigen::Dynamic> jac = robot.jacobian(q);
      const Eigen::Matrix<double, 6, Eigen::Dynamic> numeric = numeric_jacobian(robot, q);
      EXPECT_LT((jac.topRows<3>() - numeric.topRows<3>()).cwiseAbs().maxCoeff(), 1e-6) << name;
      EXPECT_LT((jac.bottomRows<3>() - numeric.bottomRows<3>()).cwiseAbs().maxCoeff(), 1e-6) << name;
    }
  }
}

TEST(RobotModel, FkAndJacobianInOnePassAgreeWithTheSeparateCalls) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::mt19937 rng(3);
  Eigen::Isometry3d pose;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac;
  for (int sample = 0; sample < 20; ++sample) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    robot.fk_and_jacobian(q, pose, jac);
    EXPECT_TRUE(pose.isApprox(robot.fk(q), 1e-15));
    EXPECT_TRUE(jac.isApprox(robot.jacobian(q), 1e-15));
  }
}

// Fixed joints with rpy, a continuous joint about x, a prismatic joint along a non-unit axis and a
// revolute joint about y behind a pitched origin.
const char* kMixedUrdf = R"(<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="tool"/>
  <link name="side"/>
  <joint name="mount" type="fixed">
    <parent link="base"/><child link="l1"/><origin xyz="0.1 0 0.2" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="roll" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0.3 0" rpy="1.5707963267948966 0 0"/><axis xyz="1 0 0"/>
    <limit effort="10" velocity="3"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="l2"/><child link="l3"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 3 4"/>
    <limit lower="-0.1" upper="0.5" velocity="0.25" effort="100"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="l3"/><child link="l4"/><origin xyz="0.2 0 0" rpy="0 0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="2" velocity="1.5" effort="10"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="l4"/><child link="tool"/><origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <joint name="branch" type="fixed">
    <parent link="l1"/><child link="side"/><origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>)";

// The same chain multiplied out by hand.
Eigen::Isometry3d mixed_fk(double roll, double slide, double pitch) {
  using Eigen::AngleAxisd;
  using Eigen::Translation3d;
  using Eigen::Vector3d;
  return Translation3d(0.1, 0, 0.2) * AngleAxisd(kPi / 2, Vector3d::UnitZ()) * Translation3d(0, 0.3, 0) *
         AngleAxisd(kPi / 2, Vector3d::UnitX()) * AngleAxisd(roll, Vector3d::UnitX()) * Translation3d(0, 0, 0.1) *
         Translation3d(slide * Vector3d(0, 0.6, 0.8)) * Translation3d(0.2, 0, 0) * AngleAxisd(0.3, Vector3d::UnitY()) *
         AngleAxisd(pitch, Vector3d::UnitY()) * Translation3d(0, 0, 0.05);
}

TEST(RobotModel, MixedJointTypesConvertCorrectly) {
  const RobotModel robot = RobotModel::from_urdf_string(kMixedUrdf, "base", "tool");
  EXPECT_EQ(robot.name(), "mixed");
  EXPECT_EQ(robot.joint_names(), (std::vector<std::string>{"roll", "slide", "pitch"}));
  const double inf = std::numeric_limits<double>::infinity();
  const JointLimits& limits = robot.limits();
  EXPECT_EQ(limits.lower[0], -inf);  // continuous
  EXPECT_EQ(limits.upper[0], inf);
  EXPECT_EQ(limits.velocity[0], 3.0);
  EXPECT_DOUBLE_EQ(limits.lower[1], -0.1);
  EXPECT_DOUBLE_EQ(limits.upper[1], 0.5);
  EXPECT_DOUBLE_EQ(limits.velocity[1], 0.25);
  EXPECT_EQ(limits.velocity[2], 1.5);
  // URDF has no acceleration or jerk: the documented defaults, never inf.
  EXPECT_DOUBLE_EQ(limits.acceleration[1], kDefaultAccelerationPerVelocity * 0.25);
  EXPECT_DOUBLE_EQ(limits.jerk[2], kDefaultJerkPerAcceleration * kDefaultAccelerationPerVelocity * 1.5);

  // Worked by hand: at q = 0 the l4 origin is at (-0.1, 0.2, 0.2) and the 5 cm flange, pitched by
  // 0.3 rad and turned by the two quarter turns, points along (cos 0.3, sin 0.3, 0).
  const Eigen::Vector3d by_hand(-0.1 + 0.05 * std::cos(0.3), 0.2 + 0.05 * std::sin(0.3), 0.2);
  EXPECT_LT((robot.fk(Eigen::Vector3d::Zero()).translation() - by_hand).norm(), 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int sample = 0; sample < 200; ++sample) {
    const Eigen::Vector3d q(3 * u(rng), 0.2 + 0.3 * u(rng), 0.5 + u(rng));
    expect_pose_near(robot.fk(q), mixed_fk(q[0], q[1], q[2]), 1e-12);
    const Eigen::Matrix<double, 6, Eigen::Dynamic> numeric = numeric_jacobian(robot, q);
    EXPECT_LT((robot.jacobian(q) - numeric).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(RobotModel, MixedChainAgreesWithKdlsOwnSolvers) {
  // parse_urdf_chain's KDL::Chain, evaluated by KDL, against RobotModel's own chain walk.
  const detail::UrdfChain parsed = detail::parse_urdf_chain(kMixedUrdf, "base", "tool");
  ASSERT_EQ(parsed.chain.getNrOfJoints(), 3u);
  ASSERT_EQ(parsed.chain.getNrOfSegments(), 5u);
  KDL::ChainFkSolverPos_recursive fk_solver(parsed.chain);
  KDL::ChainJntToJacSolver jac_solver(parsed.chain);
  const RobotModel robot = RobotModel::from_urdf_string(kMixedUrdf, "base", "tool");
  const Eigen::Vector3d q(0.7, 0.3, -0.4);
  KDL::JntArray kdl_q(3);
  kdl_q.data = q;
  KDL::Frame frame;
  ASSERT_GE(fk_solver.JntToCart(kdl_q, frame), 0);
  KDL::Jacobian kdl_jac(3);
  ASSERT_GE(jac_solver.JntToJac(kdl_q, kdl_jac), 0);
  const Eigen::Isometry3d pose = robot.fk(q);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(pose.translation()[i], frame.p[i], 1e-12);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(pose.linear()(i, j), frame.M(i, j), 1e-12);
  }
  EXPECT_LT((robot.jacobian(q) - kdl_jac.data).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RobotModel, JointFramesEndAtTheTip) {
  const RobotModel robot = RobotModel::from_urdf_string(kMixedUrdf, "base", "tool");
  const Eigen::Vector3d q(0.4, 0.1, 0.9);
  const std::vector<Eigen::Isometry3d> frames = robot.joint_frames(q);
  ASSERT_EQ(frames.size(), 4u);
  expect_pose_near(frames.back(), robot.fk(q), 1e-15);
  // The "pitch" joint's child link l4 is the tool minus the 5 cm flange.
  expect_pose_near(frames[2], robot.fk(q) * Eigen::Translation3d(0, 0, -0.05), 1e-12);
}

TEST(RobotModel, SubChainStartsAtTheNamedBase) {
  const RobotModel robot = RobotModel::from_urdf_string(kMixedUrdf, "l2", "tool");
  EXPECT_EQ(robot.joint_names(), (std::vector<std::string>{"slide", "pitch"}));
  const Eigen::Isometry3d base_to_l2 = mixed_fk(0, 0, 0) * Eigen::Translation3d(0, 0, -0.05) *
                                       Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()) *
                                       Eigen::Translation3d(-0.2, 0, 0) * Eigen::Translation3d(0, 0, -0.1);
  expect_pose_near(base_to_l2 * robot.fk(Eigen::Vector2d(0.2, 0.5)), mixed_fk(0, 0.2, 0.5), 1e-12);
}

void expect_model_error(const std::string& xml, const std::string& base, const std::string& tip,
                        const std::vector<std::string>& fragments) {
  try {
    RobotModel::from_urdf_string(xml, base, tip);
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    for (const std::string& fragment : fragments)
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what() << " lacks " << fragment;
  }
}

TEST(RobotModel, UrdfErrorsNameWhatIsAtFault) {
  expect_model_error("<robot name='x'><link name='a'/>", "a", "a", {"URDF is invalid"});
  expect_model_error("   ", "a", "b", {"empty"});
  expect_model_error(kMixedUrdf, "nowhere", "tool", {"'nowhere'", "base_link"});
  expect_model_error(kMixedUrdf, "base", "gripper", {"'gripper'", "tip_link"});
  expect_model_error(kMixedUrdf, "l3", "side", {"no chain", "'side'", "'l3'"});  // side hangs off l1
  expect_model_error(kMixedUrdf, "tool", "base", {"no chain", "'base'", "'tool'"});
  expect_model_error(kMixedUrdf, "l4", "tool", {"no movable joint"});
  std::string floating = kMixedUrdf;
  floating.replace(floating.find("type=\"prismatic\""), 16, "type=\"floating\" ");
  expect_model_error(floating, "base", "tool", {"'slide'", "floating"});
}

TEST(RobotModel, UrdfFileErrorsNameTheFile) {
  try {
    RobotModel::from_urdf_file("/nonexistent/robot.urdf", "a", "b");
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos) << e.what();
  }
  const std::string path = testing::TempDir() + "/mixed.urdf";
  std::ofstream(path) << kMixedUrdf;
  EXPECT_EQ(RobotModel::from_urdf_file(path, "base", "tool").dof(), 3);
  try {
    RobotModel::from_urdf_file(path, "base", "gripper");
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'gripper'"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, ShippedDataFilesLoadLikeTheEmbeddedCopies) {
  for (const std::string& name : RobotModel::builtin_names()) {
    const RobotModel file = RobotModel::from_urdf_file(
        std::string(FREECOVER_SOURCE_DIR) + "/data/robots/" + name + ".urdf", "panda_link0", "panda_link8");
    const RobotModel embedded = RobotModel::builtin(name);
    const Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(7, -0.5, 0.5);
    EXPECT_TRUE(file.fk(q).isApprox(embedded.fk(q), 1e-15)) << name;
    EXPECT_EQ(file.limits().upper, embedded.limits().upper) << name;
  }
}

TEST(RobotModel, JointVectorsAreChecked) {
  const RobotModel robot = RobotModel::builtin("panda");
  EXPECT_THROW(robot.fk(Eigen::VectorXd::Zero(6)), InvalidInputError);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[2] = std::nan("");
  EXPECT_THROW(robot.jacobian(q), InvalidInputError);
  EXPECT_THROW(robot.joint_frames(Eigen::VectorXd::Zero(8)), InvalidInputError);
}

TEST(RobotModel, LimitsAreCheckedAndReplaceable) {
  RobotModel robot = RobotModel::builtin("panda");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  EXPECT_FALSE(robot.within_limits(q));  // q4 = 0 is above its upper limit -0.0698
  q[3] = -1.0;
  q[5] = 1.0;
  EXPECT_TRUE(robot.within_limits(q));
  q[0] = 2.8974;
  EXPECT_FALSE(robot.within_limits(q));
  EXPECT_TRUE(robot.within_limits(q, 1e-3));

  JointLimits limits = robot.limits();
  limits.acceleration.setConstant(5.0);
  robot.set_limits(limits);
  EXPECT_EQ(robot.limits().acceleration[0], 5.0);
  EXPECT_EQ(RobotModel::builtin("panda").limits().acceleration[0], 15.0);  // copies do not share limits

  JointLimits short_limits = limits;
  short_limits.jerk.resize(6);
  EXPECT_THROW(robot.set_limits(short_limits), InvalidInputError);
  JointLimits crossed = limits;
  crossed.lower[2] = 3.0;
  EXPECT_THROW(robot.set_limits(crossed), InvalidInputError);
  JointLimits zero_velocity = limits;
  zero_velocity.velocity[0] = 0.0;
  EXPECT_THROW(robot.set_limits(zero_velocity), InvalidInputError);
}

TEST(RobotModel, ConstCallsAreThreadSafe) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::mt19937 rng(9);
  std::vector<Eigen::VectorXd> configurations;
  for (int i = 0; i < 200; ++i) configurations.push_back(random_configuration(robot, rng));
  std::vector<Eigen::Isometry3d> expected;
  for (const auto& q : configurations) expected.push_back(robot.fk(q));
  std::array<int, 4> mismatches{};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 50; ++repeat)
        for (std::size_t i = 0; i < configurations.size(); ++i)
          if (!robot.fk(configurations[i]).isApprox(expected[i], 0.0)) ++mismatches[t];
    });
  for (auto& thread : threads) thread.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

}  // namespace
}  // namespace freecover
