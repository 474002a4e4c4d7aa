#include "path/rest_spline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace freecover::detail {
namespace {

// Uneven knots and a joint that reverses: the cases a path produces.
struct Knots {
  std::vector<double> times{0.0, 0.3, 0.5, 1.1, 1.2, 2.0};
  Eigen::MatrixXd values;
  Knots() {
    values.resize(6, 2);
    values << 0.0, 1.0, 0.2, 0.9, 0.5, 0.9, 0.4, 0.5, 0.45, 0.45, 0.9, 0.0;
  }
};

struct State {
  Eigen::VectorXd q, dq, ddq;
};

State at(const RestSpline& s, double t) {
  State out{Eigen::VectorXd(s.joints()), Eigen::VectorXd(s.joints()), Eigen::VectorXd(s.joints())};
  s.evaluate(t, out.q, out.dq, out.ddq);
  return out;
}

TEST(RestSpline, PassesThroughEveryKnot) {
  const Knots k;
  const RestSpline s(k.times, k.values);
  for (size_t i = 0; i < k.times.size(); ++i)
    EXPECT_LT((at(s, k.times[i]).q - k.values.row(i).transpose()).norm(), 1e-12) << "knot " << i;
  EXPECT_DOUBLE_EQ(s.duration(), 2.0);
}

TEST(RestSpline, StartsAndEndsAtRest) {
  const Knots k;
  const RestSpline s(k.times, k.values);
  for (double t : {0.0, 2.0}) {
    const State x = at(s, t);
    EXPECT_LT(x.dq.norm(), 1e-12) << "t = " << t;
    EXPECT_LT(x.ddq.norm(), 1e-12) << "t = " << t;
  }
}

TEST(RestSpline, VelocityAndAccelerationAreContinuous) {
  const Knots k;
  const RestSpline s(k.times, k.values);
  // Also across the two extra knots in the first and last segment (their midpoints).
  std::vector<double> joins(k.times.begin() + 1, k.times.end() - 1);
  joins.push_back(0.15);
  joins.push_back(1.6);
  const double h = 1e-7;
  for (double t : joins) {
    const State before = at(s, t - h), after = at(s, t + h);
    EXPECT_LT((before.q - after.q).norm(), 1e-5) << "t = " << t;
    EXPECT_LT((before.dq - after.dq).norm(), 1e-4) << "t = " << t;
    EXPECT_LT((before.ddq - after.ddq).norm(), 1e-3) << "t = " << t;
  }
}

TEST(RestSpline, DerivativesMatchFiniteDifferences) {
  const Knots k;
  const RestSpline s(k.times, k.values);
  const double h = 1e-6;
  for (double t = 0.05; t < 1.95; t += 0.0731) {
    const State x = at(s, t), ahead = at(s, t + h), behind = at(s, t - h);
    EXPECT_LT((x.dq - (ahead.q - behind.q) / (2 * h)).norm(), 1e-6) << "t = " << t;
    EXPECT_LT((x.ddq - (ahead.dq - behind.dq) / (2 * h)).norm(), 1e-5) << "t = " << t;
  }
}

TEST(RestSpline, SegmentPeaksBoundDenseSamplesTightly) {
  const Knots k;
  const RestSpline s(k.times, k.values);
  for (int seg = 0; seg + 1 < static_cast<int>(k.times.size()); ++seg) {
    const SegmentPeaks p = s.peaks(seg);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(2), a = Eigen::VectorXd::Zero(2), j = Eigen::VectorXd::Zero(2);
    const int n = 2000;
    State previous = at(s, k.times[seg]);
    for (int i = 0; i <= n; ++i) {
      const double t = k.times[seg] + (k.times[seg + 1] - k.times[seg]) * i / n;
      const State x = at(s, t);
      v = v.cwiseMax(x.dq.cwiseAbs());
      a = a.cwiseMax(x.ddq.cwiseAbs());
      if (i > 0) j = j.cwiseMax(((x.ddq - previous.ddq) / ((k.times[seg + 1] - k.times[seg]) / n)).cwiseAbs());
      previous = x;
    }
    for (int d = 0; d < 2; ++d) {
      SCOPED_TRACE("segment " + std::to_string(seg) + " joint " + std::to_string(d));
      EXPECT_GE(p.velocity[d], v[d] - 1e-12);
      EXPECT_NEAR(p.velocity[d], v[d], 1e-5);
      EXPECT_GE(p.acceleration[d], a[d] - 1e-12);
      EXPECT_NEAR(p.acceleration[d], a[d], 1e-9);
      EXPECT_NEAR(p.jerk[d], j[d], 1e-6 * std::max(1.0, j[d]));
    }
  }
}

TEST(RestSpline, TwoKnotsMakeAStraightRestToRestMove) {
  const RestSpline s({0.0, 1.0}, (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished());
  EXPECT_NEAR(at(s, 0.5).q[0], 0.5, 1e-12);  // symmetric
  EXPECT_LT(at(s, 1.0).dq.norm(), 1e-12);
  for (double t = 0.0; t < 1.0; t += 0.01) EXPECT_GE(at(s, t).dq[0], -1e-12);  // no overshoot backwards
}

TEST(RestSpline, ScalingTimeScalesTheDerivatives) {
  const Knots k;
  std::vector<double> slow = k.times;
  for (double& t : slow) t *= 2.0;
  const RestSpline fast(k.times, k.values), stretched(slow, k.values);
  for (int seg = 0; seg < 5; ++seg) {
    EXPECT_NEAR(stretched.peaks(seg).velocity.maxCoeff(), fast.peaks(seg).velocity.maxCoeff() / 2, 1e-12);
    EXPECT_NEAR(stretched.peaks(seg).acceleration.maxCoeff(), fast.peaks(seg).acceleration.maxCoeff() / 4, 1e-12);
    EXPECT_NEAR(stretched.peaks(seg).jerk.maxCoeff(), fast.peaks(seg).jerk.maxCoeff() / 8, 1e-9);
  }
}

}  // namespace
}  // namespace freecover::detail
