#pragma once
// The geometric path of the timing stage: the joint-space polyline through the waypoint
// configurations (the straight lines Stage B checked), over a path parameter s (m) that grows with the
// spray spot's arc length, with each interior corner k rounded by a C2 blend of half-width
// r_k = kBlendShare * min(h_k-1, h_k) (h: knot intervals). The blend adds to the polyline the slope
// change times psi(x) = (r_k - |x|)^3 / (6 r_k^2) (a triangle kernel's average minus the kink), so on an
// interval [s_k, s_k+1] the curve is its line plus the blends of its two knots (no other reaches it):
//  - each joint stays within the range of the four nodes k-1 .. k+2 (position limits hold wherever the
//    nodes hold them);
//  - per joint, |q(s) - L(s)| <= departure(k) + departure(k+1), departure(k) = |d_k - d_k-1| * r_k / 6
//    (d: the slopes of the lines, rad/m), each at most (|q_k - q_k-1| + |q_k+1 - q_k|) / 6;
//  - the tool axis turns by at most the sum over joints of that, against the same point of the line.
// Blends that reach the neighbouring knots spread a corner's curvature as a cubic B-spline does: half
// the peak joint acceleration of blends that stop at the intervals' middles, which slowed the spray
// spot on the passes. q'' is continuous and q''' bounded (|d_k - d_k-1| / r_k^2), as the acceleration
// and jerk limits need.

#include <Eigen/Core>
#include <vector>

namespace freecover::detail {

/// Of the shorter neighbouring knot interval: a corner's blend half-width (a blend reaches at most
/// the neighbouring knots: two blends overlap on an interval, never three).
constexpr double kBlendShare = 1.0;

/// q and its first three derivatives with respect to s at one parameter value.
struct CurvePoint {
  Eigen::VectorXd q, d1, d2, d3;  ///< rad, rad/m, rad/m^2, rad/m^3
};

class JointCurve {
 public:
  /// knots: s_0 < s_1 < ... (m), at least two; values: one row per knot, one column per joint (rad);
  /// shares: per knot, its blend's share of the shorter neighbouring interval in [0, kBlendShare] (empty:
  /// kBlendShare everywhere; 0: the corner itself). Throws InvalidInputError when the knots do not
  /// increase or the sizes disagree.
  JointCurve(std::vector<double> knots, Eigen::MatrixXd values, const std::vector<double>& shares = {});

  int joints() const { return static_cast<int>(y_.cols()); }
  const std::vector<double>& knots() const { return s_; }
  double length() const { return s_.back() - s_.front(); }
  /// Index k of the knot interval [s_k, s_k+1] holding s (clamped to the knot range).
  int segment_at(double s) const;
  /// Position and derivatives at s (clamped to the knot range); at a node d3 is the value just after it.
  CurvePoint at(double s) const;
  /// rad per joint: the bound |d_k - d_k-1| * r_k / 6 on how far the curve leaves the polyline at knot k
  /// (zero at the two ends, which the curve passes through).
  Eigen::VectorXd departure(int knot) const;
  /// The knot whose blend holds s, or -1 where the curve is a straight line.
  int blend_at(double s) const;

 private:
  void add_blend(int knot, double x, CurvePoint& p) const;

  std::vector<double> s_;
  Eigen::MatrixXd y_;      // knot values
  Eigen::MatrixXd slope_;  // per knot interval: (y_k+1 - y_k) / h_k
  std::vector<double> r_;  // blend half-width per knot (0 at the ends)
};

}  // namespace freecover::detail
