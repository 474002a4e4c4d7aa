#pragma once
// A C2 cubic spline per joint through timed knots that starts and ends at rest (zero velocity and
// zero acceleration). The four end conditions need two free values, so the first and the last
// segment each get an extra knot whose value the solver chooses (Biagiotti & Melchiorri,
// "Trajectory Planning for Automatic Machines and Robots", sec. 4.4). The system in the knot
// accelerations stays tridiagonal.

#include <Eigen/Core>
#include <vector>

namespace freecover::detail {

/// Largest |velocity|, |acceleration| and |jerk| of each joint within one segment (exact for a cubic).
struct SegmentPeaks {
  Eigen::VectorXd velocity, acceleration, jerk;
};

class RestSpline {
 public:
  /// times: t_0 < t_1 < ... (s), at least two; values: one row per knot, one column per joint.
  RestSpline(const std::vector<double>& times, const Eigen::MatrixXd& values);

  int joints() const { return static_cast<int>(y_.cols()); }
  double duration() const { return t_.back() - t_.front(); }
  /// Position, velocity and acceleration of every joint at time t (clamped to the knot range).
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                Eigen::Ref<Eigen::VectorXd> ddq) const;
  /// Peaks over the given segment (between input knots k and k+1).
  SegmentPeaks peaks(int segment) const;

 private:
  int piece_at(double t) const;

  std::vector<double> t_;          // refined knots: the input knots plus the two extra ones
  Eigen::MatrixXd y_;              // values at the refined knots
  Eigen::MatrixXd m_;              // second derivatives at the refined knots
  std::vector<int> first_piece_;   // per input segment, its first refined piece (one extra entry at the end)
};

}  // namespace freecover::detail
