#include <freecover/error.hpp>
#include <freecover/robot/robot_model.hpp>

#include "path/node_smoothing.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

namespace freecover::detail {
namespace {

// q moved `angle` rad (largest joint) along the arm's self-motion: the null space of the 6xN Jacobian,
// integrated in small steps, so the tip pose stays.
Eigen::VectorXd along_self_motion(const RobotModel& robot, Eigen::VectorXd q, double angle) {
  const int steps = 50;
  Eigen::VectorXd previous;
  for (int s = 0; s < steps; ++s) {
    const Eigen::MatrixXd j = robot.jacobian(q);
    Eigen::VectorXd n = Eigen::FullPivLU<Eigen::MatrixXd>(j).kernel().col(0).normalized();
    if (previous.size() && n.dot(previous) < 0) n = -n;
    previous = n;
    q += n * (angle / steps / n.cwiseAbs().maxCoeff());
  }
  return q;
}

// A straight joint line (the tool sweeping across a part) with every other node moved 0.1 rad along the
// self-motion: the zig-zag Stage B's per-cell configurations leave.
std::vector<Eigen::VectorXd> zig_zag(const RobotModel& robot) {
  Eigen::VectorXd q0(7), step(7);
  q0 << 0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785;
  step << 0.01, 0.004, 0.0, -0.006, 0.0, 0.01, 0.0;
  std::vector<Eigen::VectorXd> out;
  for (int i = 0; i < 15; ++i) {
    const Eigen::VectorXd q = q0 + i * step;
    out.push_back(i % 2 ? along_self_motion(robot, q, 0.1) : q);
  }
  return out;
}

double roughness(const std::vector<Eigen::VectorXd>& q) {
  double sum = 0;
  for (size_t i = 1; i + 1 < q.size(); ++i) sum += (q[i - 1] - 2 * q[i] + q[i + 1]).norm();
  return sum;
}

struct Spot {
  Eigen::Vector3d point, axis;
};
Spot spot(const RobotModel& robot, const NodeSmoothing& o, const Eigen::VectorXd& q) {
  const Eigen::Isometry3d tcp = robot.fk(q) * o.tool;
  return {tcp.translation() + o.offset * tcp.linear().col(2), tcp.linear().col(2)};
}

NodeSmoothing options() {
  NodeSmoothing o;
  o.offset = 0.1;
  o.tool.translation() = Eigen::Vector3d(0, 0, 0.1);
  return o;
}

TEST(NodeSmoothing, FlattensASelfMotionZigZagKeepingEachSpotAndTheTiltBudget) {
  const RobotModel robot = RobotModel::builtin("panda");
  const std::vector<Eigen::VectorXd> nodes = zig_zag(robot);
  const NodeSmoothing o = options();
  for (double budget : {0.03, 0.1}) {
    const std::vector<double> tilt(nodes.size(), budget);
    const std::vector<Eigen::VectorXd> out = smooth_nodes(robot, nodes, tilt, {}, o);
    ASSERT_EQ(out.size(), nodes.size());
    EXPECT_LT(roughness(out), 0.25 * roughness(nodes)) << "budget " << budget;
    EXPECT_EQ(out.front(), nodes.front());
    EXPECT_EQ(out.back(), nodes.back());
    const JointLimits& lim = robot.limits();
    for (size_t i = 0; i < out.size(); ++i) {
      const Spot before = spot(robot, o, nodes[i]), after = spot(robot, o, out[i]);
      EXPECT_LE((after.point - before.point).norm(), 1e-4) << "node " << i;
      EXPECT_LE(std::acos(std::clamp(after.axis.dot(before.axis), -1.0, 1.0)), budget + 1e-5) << "node " << i;
      EXPECT_GE((out[i] - lim.lower).minCoeff(), o.limit_margin) << "node " << i;
      EXPECT_GE((lim.upper - out[i]).minCoeff(), o.limit_margin) << "node " << i;
      if (i > 0) EXPECT_LE((out[i] - out[i - 1]).cwiseAbs().maxCoeff(), o.max_joint_step) << "node " << i;
    }
  }
}

TEST(NodeSmoothing, KeepsTheFixedNodes) {
  const RobotModel robot = RobotModel::builtin("panda");
  const std::vector<Eigen::VectorXd> nodes = zig_zag(robot);
  std::vector<int> fixed(nodes.size(), 0);
  fixed[5] = fixed[7] = 1;
  const std::vector<Eigen::VectorXd> out = smooth_nodes(robot, nodes, std::vector<double>(nodes.size(), 0.03), fixed, options());
  EXPECT_EQ(out[5], nodes[5]);
  EXPECT_EQ(out[7], nodes[7]);
  EXPECT_NE(out[6], nodes[6]);
}

TEST(NodeSmoothing, ARepeatedNodeStaysRepeated) {
  // A lone pass step doubled (the same configuration twice): smoothed apart, the timed path would turn the
  // joints with the spot standing still there.
  const RobotModel robot = RobotModel::builtin("panda");
  std::vector<Eigen::VectorXd> nodes = zig_zag(robot);
  nodes.insert(nodes.begin() + 7, nodes[7]);
  nodes.insert(nodes.begin() + 3, 2, nodes[3]);
  std::vector<int> fixed(nodes.size(), 0);
  fixed[12] = 1;  // the twin of a fixed node keeps it too
  nodes.insert(nodes.begin() + 12, nodes[12]);
  fixed.insert(fixed.begin() + 12, 0);
  const std::vector<Eigen::VectorXd> out = smooth_nodes(robot, nodes, std::vector<double>(nodes.size(), 0.03), fixed, options());
  EXPECT_NE(out[3], nodes[3]);
  EXPECT_EQ(out[4], out[3]);
  EXPECT_EQ(out[5], out[3]);
  EXPECT_NE(out[9], nodes[9]);
  EXPECT_EQ(out[10], out[9]);
  EXPECT_EQ(out[12], nodes[12]);
  EXPECT_EQ(out[13], nodes[13]);
}

TEST(NodeSmoothing, RefusesBudgetsOfTheWrongSize) {
  const RobotModel robot = RobotModel::builtin("panda");
  const std::vector<Eigen::VectorXd> nodes = zig_zag(robot);
  EXPECT_THROW(smooth_nodes(robot, nodes, std::vector<double>(3, 0.0), {}, options()), InvalidInputError);
}

}  // namespace
}  // namespace freecover::detail
