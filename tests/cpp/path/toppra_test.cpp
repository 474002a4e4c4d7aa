#include <freecover/error.hpp>

#include "path/toppra.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace freecover::detail {
namespace {

// One joint along s in [0, 1] on a 40-piece grid: q' = 1 + 0.3 sin(5 s) (rad/m) and q'' zero except for a
// sharp peak at one grid point, as a narrow corner blend has at its knot; |q'| <= 0.5 rad/s, |q''| <= 1 rad/s^2.
struct Problem {
  std::vector<double> grid;
  std::vector<StageConstraints> stages;
};
Problem with_a_curvature_peak(double peak) {
  Problem p;
  const int pieces = 40;
  for (int i = 0; i <= pieces; ++i) {
    const double s = static_cast<double>(i) / pieces;
    p.grid.push_back(s);
    StageConstraints c;
    const double d1 = 1 + 0.3 * std::sin(5 * s), d2 = i == 25 ? peak : 0.0;
    c.a = Eigen::VectorXd::Constant(1, d1);
    c.b = Eigen::VectorXd::Constant(1, d2);
    c.lo = Eigen::VectorXd::Constant(1, -1.0);
    c.hi = Eigen::VectorXd::Constant(1, 1.0);
    c.x_max = std::pow(0.5 / d1, 2);
    p.stages.push_back(c);
  }
  return p;
}

// The rate a u + b x at both ends of every grid interval, under the interval's own u: the motion holds it
// at s_i+1 just before u changes as much as at s_i.
TEST(Toppra, HoldsTheRateLimitsAtBothEndsOfEachInterval) {
  for (double peak : {5.0, 40.0, 200.0}) {
    const Problem p = with_a_curvature_peak(peak);
    const std::vector<double> x = toppra(p.grid, p.stages);
    ASSERT_EQ(x.size(), p.grid.size());
    EXPECT_EQ(x.front(), 0.0);
    EXPECT_EQ(x.back(), 0.0);
    for (size_t i = 0; i + 1 < x.size(); ++i) {
      const double u = (x[i + 1] - x[i]) / (2 * (p.grid[i + 1] - p.grid[i]));
      for (size_t end : {i, i + 1}) {
        const StageConstraints& c = p.stages[end];
        const double rate = c.a[0] * u + c.b[0] * x[end];
        EXPECT_LE(std::abs(rate), 1.0 + 1e-9) << "peak " << peak << ", interval " << i << ", end " << end;
        EXPECT_LE(x[end], c.x_max * (1 + 1e-12)) << "peak " << peak << ", point " << end;
      }
    }
  }
}

// Away from the peak the profile still runs at the velocity limit somewhere: the end checks do not
// stop the motion.
TEST(Toppra, ReachesTheVelocityLimitBetweenTheRamps) {
  const Problem p = with_a_curvature_peak(40.0);
  const std::vector<double> x = toppra(p.grid, p.stages);
  double best = 0.0;
  for (size_t i = 0; i < x.size(); ++i) best = std::max(best, x[i] / p.stages[i].x_max);
  EXPECT_GT(best, 0.99);
}

TEST(Toppra, RefusesAGridThatDoesNotIncrease) {
  Problem p = with_a_curvature_peak(5.0);
  p.grid[3] = p.grid[2];
  EXPECT_THROW(toppra(p.grid, p.stages), InvalidInputError);
}

}  // namespace
}  // namespace freecover::detail
