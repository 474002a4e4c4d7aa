#pragma once
// Time-optimal path parameterisation by reachability analysis (TOPP-RA): H. Pham and Q.-C. Pham,
// "A New Approach to Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE
// Transactions on Robotics 34(3), 2018. A backward pass computes the controllable set of x = sdot^2
// at every grid point, a greedy forward pass takes the largest admissible u = sddot (constant on each
// grid interval). With only first-order (velocity) and second-order constraints that are linear in
// (u, x) at each grid point, each one-step set is found exactly by eliminating u (pairs of bounds).
// Each interval [s_i, s_i+1] holds the constraints of both its ends under its u (the paper's
// first-order interpolation scheme), so the rates also hold just before u changes at s_i+1.

#include <Eigen/Core>
#include <vector>

namespace freecover::detail {

/// The constraints at one grid point s_i: lo <= a * u + b * x <= hi row by row, and 0 <= x <= x_max.
struct StageConstraints {
  Eigen::VectorXd a, b, lo, hi;
  double x_max = 0.0;
};

/// x = sdot^2 at each grid point (grid: s_0 < ... < s_N, one StageConstraints per point), the
/// time-optimal profile that starts and ends at rest. u on [s_i, s_i+1] is (x_i+1 - x_i) / (2 (s_i+1 - s_i)).
/// Throws InvalidInputError when the sizes disagree or the grid does not increase.
std::vector<double> toppra(const std::vector<double>& grid, const std::vector<StageConstraints>& stages);

}  // namespace freecover::detail
