#include "path/joint_curve.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace freecover::detail {

JointCurve::JointCurve(std::vector<double> knots, Eigen::MatrixXd values, const std::vector<double>& shares)
    : s_(std::move(knots)), y_(std::move(values)) {
  const int n = static_cast<int>(s_.size());
  if (n < 2 || y_.rows() != n || (!shares.empty() && static_cast<int>(shares.size()) != n))
    throw InvalidInputError("JointCurve needs at least two knots and one value row (and blend share) per knot, got " +
                            std::to_string(n) + " knots, " + std::to_string(y_.rows()) + " rows and " +
                            std::to_string(shares.size()) + " shares");
  for (int k = 0; k + 1 < n; ++k)
    if (!(s_[k + 1] > s_[k])) throw InvalidInputError("JointCurve knots must increase, knot " + std::to_string(k + 1));
  slope_.resize(n - 1, y_.cols());
  for (int k = 0; k + 1 < n; ++k) slope_.row(k) = (y_.row(k + 1) - y_.row(k)) / (s_[k + 1] - s_[k]);
  r_.assign(n, 0.0);
  for (int k = 1; k + 1 < n; ++k) {
    const double share = shares.empty() ? kBlendShare : std::clamp(shares[k], 0.0, kBlendShare);
    r_[k] = share * std::min(s_[k] - s_[k - 1], s_[k + 1] - s_[k]);
  }
}

int JointCurve::segment_at(double s) const {
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  return std::clamp(static_cast<int>(it - s_.begin()) - 1, 0, static_cast<int>(s_.size()) - 2);
}

// The blend of knot k at x = s - s_k: the slope change times psi(x) = (r - |x|)^3 / (6 r^2), the
// triangle kernel's average minus the kink, and its derivatives.
void JointCurve::add_blend(int knot, double x, CurvePoint& p) const {
  const double r = r_[knot];
  if (r <= 0 || std::abs(x) >= r) return;
  const auto change = (slope_.row(knot) - slope_.row(knot - 1)).transpose();
  const double w = r - std::abs(x), sign = x < 0 ? -1.0 : 1.0;
  p.q += change * (w * w * w / (6 * r * r));
  p.d1 -= change * (sign * w * w / (2 * r * r));
  p.d2 += change * (w / (r * r));
  p.d3 -= change * (sign / (r * r));
}

CurvePoint JointCurve::at(double s) const {
  const int k = segment_at(s);
  const double x = std::clamp(s, s_.front(), s_.back());
  const Eigen::Index dof = y_.cols();
  CurvePoint p;
  p.q = y_.row(k).transpose() + slope_.row(k).transpose() * (x - s_[k]);
  p.d1 = slope_.row(k).transpose();
  p.d2 = Eigen::VectorXd::Zero(dof);
  p.d3 = Eigen::VectorXd::Zero(dof);
  add_blend(k, x - s_[k], p);
  add_blend(k + 1, x - s_[k + 1], p);
  return p;
}

Eigen::VectorXd JointCurve::departure(int knot) const {
  if (r_[knot] <= 0) return Eigen::VectorXd::Zero(y_.cols());
  return (slope_.row(knot) - slope_.row(knot - 1)).transpose().cwiseAbs() * (r_[knot] / 6);
}

int JointCurve::blend_at(double s) const {
  const int k = segment_at(s);
  const int near = s - s_[k] < s_[k + 1] - s ? k : k + 1;
  return std::abs(s - s_[near]) < r_[near] ? near : -1;
}

}  // namespace freecover::detail
