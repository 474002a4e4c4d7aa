#include "path/node_smoothing.hpp"

#include <freecover/error.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace freecover::detail {
namespace {

constexpr double kSpotTolerance = 1e-4;  // m: how far the spot may drift from where it was
constexpr double kDamping = 1e-8;        // of the damped least squares, for the rank-2 axis rows
constexpr double kAxisRoundOff = 1e-6;  // rad: what holding the axis leaves of its turn
constexpr int kCorrections = 3;          // Gauss-Newton steps back onto the held rows after each move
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

  // Rows 0-2: the spot point's rate (m/rad); rows 3-5: the tool axis's rate (1/rad), base frame.
  Eigen::Matrix<double, 6, Eigen::Dynamic> rates(const Eigen::VectorXd& q) const {
    Eigen::Isometry3d tip;
    Eigen::Matrix<double, 6, Eigen::Dynamic> j;
    robot_.fk_and_jacobian(q, tip, j);
    const Eigen::Isometry3d tcp = tip * o_.tool;
    const Eigen::Vector3d axis = tcp.linear().col(2);
    const Eigen::Vector3d arm = tcp.translation() + o_.offset * axis - tip.translation();
    Eigen::Matrix<double, 6, Eigen::Dynamic> out(6, q.size());
    for (Eigen::Index c = 0; c < q.size(); ++c) {
      const Eigen::Vector3d w = j.block<3, 1>(3, c);
      out.block<3, 1>(0, c) = j.block<3, 1>(0, c) + w.cross(arm);
      out.block<3, 1>(3, c) = w.cross(axis);
    }
    return out;
  }

  // The step toward `target` with the first `rows` rows of the rates held (3: the spot; 6: the axis too),
  // plus the correction back onto the spot.
  Eigen::VectorXd step(const Eigen::VectorXd& q, const Eigen::VectorXd& target, const Frame& home, int rows) const {
    const Eigen::MatrixXd j = rates(q).topRows(rows);
    const Eigen::MatrixXd gram = j * j.transpose() + kDamping * Eigen::MatrixXd::Identity(rows, rows);
    const Eigen::LDLT<Eigen::MatrixXd> solve(gram);
    Eigen::VectorXd error = Eigen::VectorXd::Zero(rows);
    const Frame here = frame(q);
    error.head<3>() = here.spot - home.spot;
    if (rows == 6) error.tail<3>() = here.axis - home.axis;
    const Eigen::VectorXd wanted = target - q;
    return wanted - j.transpose() * solve.solve(j * wanted + error);
  }

  bool admissible(const Eigen::VectorXd& q, const Frame& home, double tilt, const Eigen::VectorXd& before,
                  const Eigen::VectorXd& after) const {
    const JointLimits& lim = robot_.limits();
    if ((q - lim.lower).minCoeff() < o_.limit_margin || (lim.upper - q).minCoeff() < o_.limit_margin) return false;
    if ((q - before).cwiseAbs().maxCoeff() > o_.max_joint_step || (q - after).cwiseAbs().maxCoeff() > o_.max_joint_step)
      return false;
    const Frame f = frame(q);
    const double turn = std::atan2(f.axis.cross(home.axis).norm(), f.axis.dot(home.axis));
    return (f.spot - home.spot).norm() <= kSpotTolerance && turn <= tilt + kAxisRoundOff;
  }

  // One waypoint's move: toward the mean of its neighbours, with the axis free within the tilt budget,
  // else held; a step that breaks a bound is halved, then dropped.
  void move(std::vector<Eigen::VectorXd>& q, size_t i, const Frame& home, double tilt) const {
    const Eigen::VectorXd target = 0.5 * (q[i - 1] + q[i + 1]);
    for (int rows : {3, 6}) {
      Eigen::VectorXd dq = step(q[i], target, home, rows);
      for (int h = 0; h <= kHalvings; ++h, dq *= 0.5) {
        Eigen::VectorXd next = q[i] + dq;
        for (int k = 0; k < kCorrections; ++k) next += step(next, next, home, rows);  // back onto the spot (and axis)
        if (admissible(next, home, tilt, q[i - 1], q[i + 1])) {
          q[i] = next;
          return;
        }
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
  for (int sweep = 0; sweep < options.sweeps; ++sweep)
    for (size_t i = 1; i + 1 < n; ++i)
      if (fixed.empty() || !fixed[i]) smoother.move(q, i, home[i], std::max(0.0, tilt[i]));
  return q;
}

}  // namespace freecover::detail
