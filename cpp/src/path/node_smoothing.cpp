#include "path/node_smoothing.hpp"
#include "geometry/angle.hpp"

#include <freecover/error.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace freecover::detail {
namespace {

constexpr double kSpotTolerance = 1e-4;  // m: how far the spot may drift from where it was
constexpr double kDamping = 1e-8;        // of the damped least squares (a singular spot Jacobian)
constexpr int kHalvings = 4;             // a step that breaks a bound is halved this often, then dropped

struct Frame {
  Eigen::Vector3d spot, axis;
};

class Smoother {
 public:
  Smoother(const RobotModel& robot, const NodeSmoothing& options) : robot_(robot), o_(options) {}

  Frame frame(const Eigen::VectorXd& q) const {
    const Eigen::Isometry3d tcp = robot_.fk(q) * o_.tool;
    const Eigen::Vector3d axis = tcp.linear().col(2);
    return {tcp.translation() + o_.offset * axis, axis};
  }

  // The spot point's rate (m/rad), 3xN, base frame.
  Eigen::MatrixXd spot_rates(const Eigen::VectorXd& q) const {
    Eigen::Isometry3d tip;
    Eigen::Matrix<double, 6, Eigen::Dynamic> j;
    robot_.fk_and_jacobian(q, tip, j);
    const Eigen::Isometry3d tcp = tip * o_.tool;
    const Eigen::Vector3d axis = tcp.linear().col(2);
    const Eigen::Vector3d arm = tcp.translation() + o_.offset * axis - tip.translation();
    Eigen::MatrixXd out(3, q.size());
    for (Eigen::Index c = 0; c < q.size(); ++c)
      out.col(c) = j.block<3, 1>(0, c) + Eigen::Vector3d(j.block<3, 1>(3, c)).cross(arm);
    return out;
  }

  // The step toward `target` with the spot held (to first order), plus the correction back onto it.
  Eigen::VectorXd step(const Eigen::VectorXd& q, const Eigen::VectorXd& target, const Frame& home) const {
    const Eigen::MatrixXd j = spot_rates(q);
    const Eigen::Matrix3d gram = j * j.transpose() + kDamping * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d error = frame(q).spot - home.spot;
    const Eigen::VectorXd wanted = target - q;
    return wanted - j.transpose() * gram.ldlt().solve(j * wanted + error);
  }

  bool admissible(const Eigen::VectorXd& q, const Frame& home, double tilt, const Eigen::VectorXd& before,
                  const Eigen::VectorXd& after) const {
    const JointLimits& lim = robot_.limits();
    if ((q - lim.lower).minCoeff() < o_.limit_margin || (lim.upper - q).minCoeff() < o_.limit_margin) return false;
    if ((q - before).cwiseAbs().maxCoeff() > o_.max_joint_step || (q - after).cwiseAbs().maxCoeff() > o_.max_joint_step)
      return false;
    const Frame f = frame(q);
    const double turn = angle_between(f.axis, home.axis);
    return (f.spot - home.spot).norm() <= kSpotTolerance && turn <= tilt;
  }

  // One waypoint's move: toward the mean of its neighbours with the spot held; a step that breaks a bound
  // is halved, then dropped.
  // `after` is the waypoint after i's run of repeats (i + 1 where it has none).
  void move(std::vector<Eigen::VectorXd>& q, size_t i, size_t after, const Frame& home, double tilt) const {
    const Eigen::VectorXd target = 0.5 * (q[i - 1] + q[after]);
    Eigen::VectorXd dq = step(q[i], target, home);
    for (int h = 0; h <= kHalvings; ++h, dq *= 0.5) {
      const Eigen::VectorXd next = q[i] + dq;
      if (admissible(next, home, tilt, q[i - 1], q[after])) {
        q[i] = next;
        return;
      }
    }
  }

 private:
  const RobotModel& robot_;
  const NodeSmoothing& o_;
};

}  // namespace

std::vector<Eigen::VectorXd> smooth_nodes(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                                          const std::vector<double>& tilt, const std::vector<int>& fixed,
                                          const NodeSmoothing& options) {
  const size_t n = joints.size();
  if (tilt.size() != n || (!fixed.empty() && fixed.size() != n))
    throw InvalidInputError("smooth_nodes: " + std::to_string(n) + " configurations but " + std::to_string(tilt.size()) +
                            " tilt budgets and " + std::to_string(fixed.size()) + " fixed flags");
  std::vector<Eigen::VectorXd> q = joints;
  if (n < 3) return q;
  const Smoother smoother(robot, options);
  std::vector<Frame> home;
  for (const Eigen::VectorXd& c : joints) home.push_back(smoother.frame(c));
  // A run of one configuration repeated (a lone pass step doubled, pattern/cell_domain.hpp) moves as one, by
  // its first, so that the path does not turn on the spot there; it stays where one of it is fixed.
  const auto fixed_at = [&](size_t i) { return !fixed.empty() && fixed[i]; };
  for (int sweep = 0; sweep < options.sweeps; ++sweep)
    for (size_t i = 1; i + 1 < n; ++i) {
      if (joints[i] == joints[i - 1]) {
        q[i] = q[i - 1];
        continue;
      }
      size_t after = i + 1;
      bool held = fixed_at(i);
      for (; after < n && joints[after] == joints[i]; ++after) held = held || fixed_at(after);
      if (!held && after < n) smoother.move(q, i, after, home[i], std::max(0.0, tilt[i]));
    }
  return q;
}

}  // namespace freecover::detail
