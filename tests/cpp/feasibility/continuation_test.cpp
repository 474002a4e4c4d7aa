#include "feasibility/continuation.hpp"

#include <gtest/gtest.h>

namespace freecover::test {
namespace {

JointLimits limits(std::initializer_list<double> lower, std::initializer_list<double> upper) {
  JointLimits out;
  out.lower = Eigen::Map<const Eigen::VectorXd>(lower.begin(), static_cast<Eigen::Index>(lower.size()));
  out.upper = Eigen::Map<const Eigen::VectorXd>(upper.begin(), static_cast<Eigen::Index>(upper.size()));
  return out;
}

TEST(Continuation, BackedOffMovesJointsNearALimitInward) {
  const JointLimits l = limits({-2.0, -2.0, -2.0, -2.0}, {2.0, 2.0, 2.0, 2.0});
  const Eigen::Vector4d q(-2.0, 1.9, 0.0, -1.3);
  const Eigen::VectorXd out = detail::backed_off(q, l, 0.8, 0.15);
  EXPECT_DOUBLE_EQ(out[0], -1.85);  // at the lower limit: moved up by the shift
  EXPECT_DOUBLE_EQ(out[1], 1.75);   // near the upper limit: moved down
  EXPECT_DOUBLE_EQ(out[2], 0.0);    // far from both: kept
  EXPECT_DOUBLE_EQ(out[3], -1.2);   // 0.7 rad from the limit: to the band's edge, not past it
}

TEST(Continuation, BackedOffKeepsJointsOutsideTheBandAndStopsAtTheMiddle) {
  // A range of 1 rad: both bands of 0.8 rad cover its middle, which a backed-off joint never passes.
  const JointLimits l = limits({0.0, 0.0, 0.0}, {1.0, 1.0, 1.0});
  const Eigen::Vector3d q(0.45, 0.55, 0.5);
  const Eigen::VectorXd out = detail::backed_off(q, l, 0.8, 0.15);
  EXPECT_DOUBLE_EQ(out[0], 0.5);
  EXPECT_DOUBLE_EQ(out[1], 0.5);
  EXPECT_DOUBLE_EQ(out[2], 0.5);
  // Joints exactly on the band's edge or beyond it stay where they are.
  const JointLimits wide = limits({-2.0, -2.0}, {2.0, 2.0});
  const Eigen::Vector2d inside(-1.2, 1.0);
  EXPECT_EQ(detail::backed_off(inside, wide, 0.8, 0.15), Eigen::VectorXd(inside));
}

}  // namespace
}  // namespace freecover::test
