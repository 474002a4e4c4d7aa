#include "path/toppra.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace freecover::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTiny = 1e-12;

// A bound on u that is affine in x: u >= p + q x (lower) or u <= p + q x (upper).
struct Affine {
  double p, q;
  double at(double x) const { return p + q * x; }
};

// The bounds on u that one grid point's constraints and the next point's x-interval [next_lo,
// next_hi] give, plus the bounds on x alone.
struct OneStep {
  std::vector<Affine> lower, upper;
  double x_lo = 0.0, x_hi = kInf;

  OneStep(const StageConstraints& c, double delta, double next_lo, double next_hi) {
    x_hi = c.x_max;
    for (Eigen::Index r = 0; r < c.a.size(); ++r) {
      const double a = c.a[r], b = c.b[r];
      if (std::abs(a) > kTiny) {
        // a u in [lo - b x, hi - b x]
        Affine from_lo{c.lo[r] / a, -b / a}, from_hi{c.hi[r] / a, -b / a};
        lower.push_back(a > 0 ? from_lo : from_hi);
        upper.push_back(a > 0 ? from_hi : from_lo);
      } else if (b > kTiny) {
        x_hi = std::min(x_hi, c.hi[r] / b);
        x_lo = std::max(x_lo, c.lo[r] / b);
      } else if (b < -kTiny) {
        x_hi = std::min(x_hi, c.lo[r] / b);
        x_lo = std::max(x_lo, c.hi[r] / b);
      }
    }
    // x + 2 delta u in [next_lo, next_hi]
    lower.push_back({next_lo / (2 * delta), -1.0 / (2 * delta)});
    upper.push_back({next_hi / (2 * delta), -1.0 / (2 * delta)});
  }

  // The x-interval where some u satisfies every pair lower <= upper (Fourier-Motzkin on u); empty
  // (lo > hi) only through round-off, since x = u = 0 is always admissible when 0 is in next.
  std::pair<double, double> x_interval() const {
    double lo = x_lo, hi = x_hi;
    for (const Affine& l : lower)
      for (const Affine& u : upper) {
        const double c = l.q - u.q, rhs = u.p - l.p;  // c x <= rhs
        if (c > kTiny) hi = std::min(hi, rhs / c);
        else if (c < -kTiny) lo = std::max(lo, rhs / c);
      }
    return {std::max(lo, 0.0), hi};
  }

  // The largest admissible u at x.
  double max_u(double x) const {
    double hi = kInf, lo = -kInf;
    for (const Affine& u : upper) hi = std::min(hi, u.at(x));
    for (const Affine& l : lower) lo = std::max(lo, l.at(x));
    return std::max(hi, lo);  // round-off can leave hi a hair below lo
  }
};

// The constraints on (u, x) over grid interval [s_i, s_i+1]: point i's own, and point i+1's at the end
// of the interval, where u is still u_i and x = x_i + 2 delta u (Pham & Pham's first-order
// interpolation scheme). Point i's alone leave the end unchecked: where u jumps at s_i+1 the rates
// there under u_i can be several times their limits (a corner blend's peak of q'' sits at a knot).
StageConstraints interval(const StageConstraints& here, const StageConstraints& next, double delta) {
  const Eigen::Index m = here.a.size(), k = next.a.size();
  StageConstraints c;
  c.a.resize(m + k);
  c.b.resize(m + k);
  c.lo.resize(m + k);
  c.hi.resize(m + k);
  c.a << here.a, next.a + 2 * delta * next.b;
  c.b << here.b, next.b;
  c.lo << here.lo, next.lo;
  c.hi << here.hi, next.hi;
  c.x_max = here.x_max;
  return c;
}

}  // namespace

std::vector<double> toppra(const std::vector<double>& grid, const std::vector<StageConstraints>& stages) {
  const int n = static_cast<int>(grid.size());
  if (n < 2 || static_cast<int>(stages.size()) != n)
    throw InvalidInputError("toppra needs at least two grid points and one constraint set per point, got " +
                            std::to_string(n) + " points and " + std::to_string(stages.size()) + " sets");
  for (int i = 0; i + 1 < n; ++i)
    if (!(grid[i + 1] > grid[i])) throw InvalidInputError("toppra: the grid must increase, point " + std::to_string(i + 1));

  std::vector<StageConstraints> joint;
  joint.reserve(n - 1);
  for (int i = 0; i + 1 < n; ++i) joint.push_back(interval(stages[i], stages[i + 1], grid[i + 1] - grid[i]));
  // Backward pass: the controllable sets K_i = [lo_i, hi_i], K_N = {0} (rest at the end).
  std::vector<double> lo(n, 0.0), hi(n, 0.0);
  for (int i = n - 2; i >= 0; --i) {
    const auto [l, h] = OneStep(joint[i], grid[i + 1] - grid[i], lo[i + 1], hi[i + 1]).x_interval();
    hi[i] = std::max(h, 0.0);
    lo[i] = std::min(l, hi[i]);
  }
  // Forward pass from rest: the largest u that keeps x in the next controllable set.
  std::vector<double> x(n, 0.0);
  for (int i = 0; i + 1 < n; ++i) {
    const double delta = grid[i + 1] - grid[i];
    const double u = OneStep(joint[i], delta, lo[i + 1], hi[i + 1]).max_u(x[i]);
    x[i + 1] = std::clamp(x[i] + 2 * delta * u, lo[i + 1], hi[i + 1]);
  }
  x[n - 1] = 0.0;
  return x;
}

}  // namespace freecover::detail
