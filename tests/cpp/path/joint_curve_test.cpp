#include <freecover/error.hpp>
#include "geometry/angle.hpp"
#include <freecover/robot/robot_model.hpp>

#include "path/joint_curve.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace freecover::detail {
namespace {


// The point of the polyline through the knots at s.
Eigen::VectorXd polyline(const std::vector<double>& s, const Eigen::MatrixXd& y, double at) {
  size_t k = 0;
  while (k + 2 < s.size() && at > s[k + 1]) ++k;
  const double f = (at - s[k]) / (s[k + 1] - s[k]);
  return ((1 - f) * y.row(k) + f * y.row(k + 1)).transpose();
}

// Angle between the tool axes (z of the TCP) of two configurations, rad.
double axis_angle(const RobotModel& robot, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::Vector3d za = robot.fk(a).linear().col(2), zb = robot.fk(b).linear().col(2);
  return std::atan2(za.cross(zb).norm(), za.dot(zb));
}

// Nodes as Stage B leaves them near a limit: the Panda's J6 driven to 0.005 rad inside its lower limit and
// back over a few cells, with uneven knot intervals and every other joint wandering a joint step at most.
struct Nodes {
  std::vector<double> s;
  Eigen::MatrixXd y;
};
Nodes nodes_near_a_limit(const RobotModel& robot) {
  const JointLimits& lim = robot.limits();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(-0.05, 0.05), gap(0.004, 0.015);
  const int n = 14;
  Nodes out;
  out.y.resize(n, robot.dof());
  Eigen::VectorXd q(robot.dof());
  q << 0.1, -0.3, 0.0, -2.0, 0.2, 1.0, 0.7;
  const double j6[n] = {0.4, 0.25, 0.12, 0.05, 0.005, 0.005, 0.005, 0.03, 0.005, 0.1, 0.2, 0.1, 0.3, 0.35};
  for (int k = 0; k < n; ++k) {
    out.s.push_back(k == 0 ? 0.0 : out.s.back() + gap(rng));
    for (int j = 0; j < robot.dof(); ++j) q[j] += step(rng);
    q[5] = lim.lower[5] + j6[k];
    out.y.row(k) = q.transpose();
  }
  return out;
}

TEST(JointCurve, StaysWithinItsStatedDepartureFromTheCheckedLines) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Nodes n = nodes_near_a_limit(robot);
  const JointCurve curve(n.s, n.y);
  const JointLimits& lim = robot.limits();
  const int knots = static_cast<int>(n.s.size());
  for (int k = 0; k + 1 < knots; ++k) {
    for (int i = 0; i <= 200; ++i) {
      const double s = n.s[k] + (n.s[k + 1] - n.s[k]) * i / 200.0;
      SCOPED_TRACE("interval " + std::to_string(k) + " s = " + std::to_string(s));
      const Eigen::VectorXd q = curve.at(s).q;
      // The bounds of the interval's two knots, whose blends overlap on it.
      const Eigen::VectorXd off = (q - polyline(n.s, n.y, s)).cwiseAbs();
      const Eigen::VectorXd bound = curve.departure(k) + curve.departure(k + 1);
      for (int j = 0; j < robot.dof(); ++j) {
        EXPECT_LE(off[j], bound[j] + 1e-12) << "joint " << j + 1;
        // Each joint within the range of the four nodes around the interval: the position limits hold.
        const int lo = std::max(k - 1, 0), hi = std::min(k + 2, knots - 1);
        EXPECT_GE(q[j], n.y.col(j).segment(lo, hi - lo + 1).minCoeff() - 1e-12) << "joint " << j + 1;
        EXPECT_LE(q[j], n.y.col(j).segment(lo, hi - lo + 1).maxCoeff() + 1e-12) << "joint " << j + 1;
        EXPECT_GE(q[j], lim.lower[j]);
      }
      // The tool axis turns from the line's by at most the summed joint departure.
      EXPECT_LE(axis_angle(robot, q, polyline(n.s, n.y, s)), bound.sum() + 1e-9);
    }
  }
  // The stated bound in joint steps: a sixth of the two steps at the node.
  for (int k = 1; k + 1 < knots; ++k) {
    const Eigen::VectorXd steps =
        (n.y.row(k) - n.y.row(k - 1)).cwiseAbs().transpose() + (n.y.row(k + 1) - n.y.row(k)).cwiseAbs().transpose();
    EXPECT_LE((curve.departure(k) - steps / 6).maxCoeff(), 1e-12) << "knot " << k;
  }
}

TEST(JointCurve, NearAlphaTheTiltLeavesTheCheckedLineByAtMostTheBound) {
  // A joint path whose tool axis sits 9.9 deg from a fixed "normal" at the nodes and no more than that on the
  // straight lines between them (what Stage B checks), turning J7 and J5 back and forth: on the curve the
  // tilt exceeds the lines' by at most the summed departure bound.
  const RobotModel robot = RobotModel::builtin("panda");
  std::vector<double> s;
  Eigen::MatrixXd y(9, 7);
  for (int k = 0; k < 9; ++k) {
    s.push_back(0.01 * k + (k % 2 ? 0.003 : 0.0));
    y.row(k) << 0.0, 0.2, 0.0, -1.8, (k % 2 ? 0.06 : -0.06), 2.0, 0.8 + 0.05 * (k % 3);
  }
  const JointCurve curve(s, y);
  const Eigen::Vector3d normal = -robot.fk(y.row(0).transpose()).linear().col(2);
  auto tilt = [&](const Eigen::VectorXd& q) {
    const Eigen::Vector3d a = robot.fk(q).linear().col(2);
    return std::atan2(a.cross(-normal).norm(), a.dot(-normal));
  };
  double line_max = 0;
  for (int i = 0; i <= 800; ++i) line_max = std::max(line_max, tilt(polyline(s, y, s.back() * i / 800.0)));
  double bound = 0;
  for (int k = 0; k + 1 < 9; ++k) bound = std::max(bound, (curve.departure(k) + curve.departure(k + 1)).sum());
  for (int i = 0; i <= 800; ++i) {
    const double at = s.back() * i / 800.0;
    EXPECT_LE(tilt(curve.at(at).q), line_max + bound + 1e-9) << "s = " << at;
  }
  EXPECT_GT(bound, 0.0);
  // Three quarters of alpha (it was half while blends stopped at the intervals' middles): blends that
  // reach the neighbouring nodes double each corner's bound and two of them meet on an interval. The
  // bound is a worst case over the joints' signs; where a timed sample still tilts past alpha, the
  // timer narrows that blend (TrajectoryTimer tests), so alpha holds on the samples either way.
  EXPECT_LT(bound, 0.75 * kPi / 180 * 10) << "the bound stays below alpha for joint steps of 0.12 rad";
}

TEST(JointCurve, DerivativesAgreeWithDifferencesAndAreContinuous) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Nodes n = nodes_near_a_limit(robot);
  const JointCurve curve(n.s, n.y);
  const double h = 1e-6;
  for (double s = n.s.front() + 2 * h; s < n.s.back() - 2 * h; s += 1.3e-4) {
    const CurvePoint p = curve.at(s), ahead = curve.at(s + h), behind = curve.at(s - h);
    const double scale = 1 + p.d1.cwiseAbs().maxCoeff();
    EXPECT_LT(((ahead.q - behind.q) / (2 * h) - p.d1).cwiseAbs().maxCoeff(), 1e-5 * scale) << s;
    // q'' is continuous: it changes by at most |q'''| * 2h over the step.
    const double jump = (ahead.d2 - behind.d2).cwiseAbs().maxCoeff();
    EXPECT_LE(jump, 2 * h * std::max(ahead.d3.cwiseAbs().maxCoeff(), behind.d3.cwiseAbs().maxCoeff()) + 1e-6) << s;
  }
  // Through both ends, and a straight line where a knot is no corner.
  EXPECT_LT((curve.at(n.s.front()).q - n.y.row(0).transpose()).norm(), 1e-12);
  EXPECT_LT((curve.at(n.s.back()).q - n.y.bottomRows(1).transpose()).norm(), 1e-12);
  Eigen::MatrixXd line(3, 2);
  line << 0, 1, 1, 3, 2, 5;
  const JointCurve straight({0.0, 1.0, 2.0}, line);
  EXPECT_NEAR(straight.at(0.7).q[1], 1 + 2 * 0.7, 1e-12);
  EXPECT_NEAR(straight.at(1.0).d2.norm(), 0.0, 1e-12);
}

TEST(JointCurve, BadKnotsNameTheProblem) {
  EXPECT_THROW(JointCurve({0.0}, Eigen::MatrixXd::Zero(1, 2)), InvalidInputError);
  try {
    JointCurve({0.0, 0.0}, Eigen::MatrixXd::Zero(2, 2));
    FAIL() << "repeated knots accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("knots must increase"), std::string::npos);
  }
}

}  // namespace
}  // namespace freecover::detail
