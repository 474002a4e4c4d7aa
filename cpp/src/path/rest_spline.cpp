#include "path/rest_spline.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace freecover::detail {
namespace {

// Solves the tridiagonal system (sub, diag, super) X = rhs for every column of rhs (Thomas
// algorithm; the matrices built here are diagonally dominant, so no pivoting is needed).
Eigen::MatrixXd solve_tridiagonal(std::vector<double> sub, std::vector<double> diag, std::vector<double> super,
                                  Eigen::MatrixXd rhs) {
  const int n = static_cast<int>(diag.size());
  for (int i = 1; i < n; ++i) {
    const double w = sub[i] / diag[i - 1];
    diag[i] -= w * super[i - 1];
    rhs.row(i) -= w * rhs.row(i - 1);
  }
  rhs.row(n - 1) /= diag[n - 1];
  for (int i = n - 2; i >= 0; --i) rhs.row(i) = (rhs.row(i) - super[i] * rhs.row(i + 1)) / diag[i];
  return rhs;
}

}  // namespace

RestSpline::RestSpline(const std::vector<double>& times, const Eigen::MatrixXd& values) {
  const int m = static_cast<int>(times.size());
  if (m < 2 || values.rows() != m)
    throw InvalidInputError("RestSpline needs at least two knots and one value row per knot, got " +
                            std::to_string(m) + " knots and " + std::to_string(values.rows()) + " rows");
  for (int k = 0; k + 1 < m; ++k)
    if (!(times[k + 1] > times[k]))
      throw InvalidInputError("RestSpline knot times must increase, knot " + std::to_string(k + 1));

  // Refine: split the first and the last segment (a single segment into thirds) to make room for
  // the two free knot values.
  std::vector<int> source_row;  // input row of each refined knot, -1 for the extra knots
  for (int k = 0; k + 1 < m; ++k) {
    const int pieces = (m == 2) ? 3 : (k == 0 || k == m - 2) ? 2 : 1;
    first_piece_.push_back(static_cast<int>(t_.size()));
    for (int p = 0; p < pieces; ++p) {
      t_.push_back(times[k] + (times[k + 1] - times[k]) * p / pieces);
      source_row.push_back(p == 0 ? k : -1);
    }
  }
  t_.push_back(times.back());
  source_row.push_back(m - 1);
  const int last = static_cast<int>(t_.size()) - 1;  // refined knots 0..last
  first_piece_.push_back(last);

  const int extra_first = 1, extra_last = last - 1;
  auto h = [&](int p) { return t_[p + 1] - t_[p]; };
  // Zero velocity at the ends with zero end accelerations makes each extra value affine in its own
  // knot acceleration: y_e = base_e + gain_e * m_e.
  const double gain_first = h(0) * h(0) / 6.0, gain_last = h(last - 1) * h(last - 1) / 6.0;

  // Unknowns m_1..m_{last-1}; m_0 = m_last = 0. Row k is the C1 condition at refined knot k.
  const int n = last - 1;
  const int dof = static_cast<int>(values.cols());
  std::vector<double> sub(n, 0.0), diag(n, 0.0), super(n, 0.0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, dof);
  auto add_matrix = [&](int row, int knot, double value) {
    if (knot == row) diag[row - 1] += value;
    else if (knot == row - 1) sub[row - 1] += value;
    else super[row - 1] += value;
  };
  for (int k = 1; k <= n; ++k) {
    if (k - 1 >= 1) add_matrix(k, k - 1, h(k - 1));
    add_matrix(k, k, 2.0 * (h(k - 1) + h(k)));
    if (k + 1 <= n) add_matrix(k, k + 1, h(k));
    // The value terms 6 [ (y_{k+1}-y_k)/h_k - (y_k-y_{k-1})/h_{k-1} ], moved to the left-hand side.
    const int knots[3] = {k - 1, k, k + 1};
    const double weights[3] = {-6.0 / h(k - 1), 6.0 / h(k - 1) + 6.0 / h(k), -6.0 / h(k)};
    for (int e = 0; e < 3; ++e) {
      const int l = knots[e];
      const double w = weights[e];
      if (l == extra_first) {
        add_matrix(k, l, w * gain_first);
        rhs.row(k - 1) -= w * values.row(0);
      } else if (l == extra_last) {
        add_matrix(k, l, w * gain_last);
        rhs.row(k - 1) -= w * values.row(m - 1);
      } else {
        rhs.row(k - 1) -= w * values.row(source_row[l]);
      }
    }
  }
  const Eigen::MatrixXd interior = solve_tridiagonal(sub, diag, super, rhs);

  m_ = Eigen::MatrixXd::Zero(last + 1, dof);
  m_.middleRows(1, n) = interior;
  y_.resize(last + 1, dof);
  for (int k = 0; k <= last; ++k)
    if (source_row[k] >= 0) y_.row(k) = values.row(source_row[k]);
  y_.row(extra_first) = values.row(0) + gain_first * m_.row(extra_first);
  y_.row(extra_last) = values.row(m - 1) + gain_last * m_.row(extra_last);
}

int RestSpline::piece_at(double t) const {
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const int p = static_cast<int>(it - t_.begin()) - 1;
  return std::clamp(p, 0, static_cast<int>(t_.size()) - 2);
}

void RestSpline::evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                          Eigen::Ref<Eigen::VectorXd> ddq) const {
  t = std::clamp(t, t_.front(), t_.back());
  const int p = piece_at(t);
  const double h = t_[p + 1] - t_[p];
  const double b = (t - t_[p]) / h, a = 1.0 - b;
  const auto y0 = y_.row(p).transpose(), y1 = y_.row(p + 1).transpose();
  const auto m0 = m_.row(p).transpose(), m1 = m_.row(p + 1).transpose();
  q = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
  dq = (y1 - y0) / h - ((3 * a * a - 1) * h / 6.0) * m0 + ((3 * b * b - 1) * h / 6.0) * m1;
  ddq = a * m0 + b * m1;
}

SegmentPeaks RestSpline::peaks(int segment) const {
  const int dof = joints();
  SegmentPeaks out{Eigen::VectorXd::Zero(dof), Eigen::VectorXd::Zero(dof), Eigen::VectorXd::Zero(dof)};
  for (int p = first_piece_[segment]; p < first_piece_[segment + 1]; ++p) {
    const double h = t_[p + 1] - t_[p];
    for (int j = 0; j < dof; ++j) {
      const double y0 = y_(p, j), y1 = y_(p + 1, j), m0 = m_(p, j), m1 = m_(p + 1, j);
      auto velocity = [&](double b) {
        const double a = 1.0 - b;
        return (y1 - y0) / h - (3 * a * a - 1) * h / 6.0 * m0 + (3 * b * b - 1) * h / 6.0 * m1;
      };
      // Velocity is quadratic in time: its extremes are at the piece ends or where acceleration is zero.
      double v = std::max(std::abs(velocity(0.0)), std::abs(velocity(1.0)));
      if (m0 * m1 < 0) v = std::max(v, std::abs(velocity(m0 / (m0 - m1))));
      out.velocity[j] = std::max(out.velocity[j], v);
      out.acceleration[j] = std::max({out.acceleration[j], std::abs(m0), std::abs(m1)});
      out.jerk[j] = std::max(out.jerk[j], std::abs(m1 - m0) / h);
    }
  }
  return out;
}

}  // namespace freecover::detail
