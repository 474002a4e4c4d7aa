#pragma once
// The geometric path of the timing stage: a natural C2 cubic spline q(s) per joint through the
// waypoint configurations, over a path parameter s (m) that grows with the spray spot's arc length.

#include <Eigen/Core>
#include <vector>

namespace freecover::detail {

/// q and its first three derivatives with respect to s at one parameter value.
struct CurvePoint {
  Eigen::VectorXd q, d1, d2, d3;  ///< rad, rad/m, rad/m^2, rad/m^3
};

class JointCurve {
 public:
  /// knots: s_0 < s_1 < ... (m), at least two; values: one row per knot, one column per joint (rad).
  /// Throws InvalidInputError when the knots do not increase or the sizes disagree.
  JointCurve(std::vector<double> knots, Eigen::MatrixXd values);

  int joints() const { return static_cast<int>(y_.cols()); }
  const std::vector<double>& knots() const { return s_; }
  double length() const { return s_.back() - s_.front(); }
  /// Index k of the knot interval [s_k, s_k+1] holding s (clamped to the knot range).
  int segment_at(double s) const;
  /// Position and derivatives at s (clamped to the knot range); d3 is the one of segment_at(s).
  CurvePoint at(double s) const;

 private:
  std::vector<double> s_;
  Eigen::MatrixXd y_;  // knot values
  Eigen::MatrixXd m_;  // second derivatives at the knots (natural: zero at both ends)
};

}  // namespace freecover::detail
