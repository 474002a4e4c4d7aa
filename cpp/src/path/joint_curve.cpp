#include "path/joint_curve.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <string>

namespace freecover::detail {

JointCurve::JointCurve(std::vector<double> knots, Eigen::MatrixXd values) : s_(std::move(knots)), y_(std::move(values)) {
  const int n = static_cast<int>(s_.size());
  if (n < 2 || y_.rows() != n)
    throw InvalidInputError("JointCurve needs at least two knots and one value row per knot, got " +
                            std::to_string(n) + " knots and " + std::to_string(y_.rows()) + " rows");
  for (int k = 0; k + 1 < n; ++k)
    if (!(s_[k + 1] > s_[k])) throw InvalidInputError("JointCurve knots must increase, knot " + std::to_string(k + 1));
  // Natural spline: tridiagonal system in the interior second derivatives (Thomas algorithm; the
  // matrix is strictly diagonally dominant).
  m_ = Eigen::MatrixXd::Zero(n, y_.cols());
  if (n == 2) return;
  std::vector<double> diag(n, 0.0), super(n, 0.0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, y_.cols());
  for (int k = 1; k + 1 < n; ++k) {
    const double h0 = s_[k] - s_[k - 1], h1 = s_[k + 1] - s_[k];
    diag[k] = 2.0 * (h0 + h1);
    super[k] = h1;
    rhs.row(k) = 6.0 * ((y_.row(k + 1) - y_.row(k)) / h1 - (y_.row(k) - y_.row(k - 1)) / h0);
    if (k > 1) {
      const double w = h0 / diag[k - 1];
      diag[k] -= w * super[k - 1];
      rhs.row(k) -= w * rhs.row(k - 1);
    }
  }
  m_.row(n - 2) = rhs.row(n - 2) / diag[n - 2];
  for (int k = n - 3; k >= 1; --k) m_.row(k) = (rhs.row(k) - super[k] * m_.row(k + 1)) / diag[k];
}

int JointCurve::segment_at(double s) const {
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  return std::clamp(static_cast<int>(it - s_.begin()) - 1, 0, static_cast<int>(s_.size()) - 2);
}

CurvePoint JointCurve::at(double s) const {
  const int k = segment_at(s);
  const double h = s_[k + 1] - s_[k];
  const double a = std::clamp(s, s_.front(), s_.back()) - s_[k], b = h - a;
  const auto y0 = y_.row(k).transpose(), y1 = y_.row(k + 1).transpose();
  const auto m0 = m_.row(k).transpose(), m1 = m_.row(k + 1).transpose();
  CurvePoint p;
  p.q = (m0 * (b * b * b) + m1 * (a * a * a)) / (6 * h) + (y0 / h - m0 * h / 6) * b + (y1 / h - m1 * h / 6) * a;
  p.d1 = (m1 * (a * a) - m0 * (b * b)) / (2 * h) + (y1 - y0) / h - (m1 - m0) * h / 6;
  p.d2 = (m0 * b + m1 * a) / h;
  p.d3 = (m1 - m0) / h;
  return p;
}

}  // namespace freecover::detail
