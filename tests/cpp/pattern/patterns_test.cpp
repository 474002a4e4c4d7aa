// The pattern generators on synthetic uv domains (no mesh): start-direction test, raster, split, spirals.
#include "pattern/patterns.hpp"
#include "pattern_test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include <freecover/error.hpp>

namespace freecover::pattern_detail {
namespace {

using pattern_test::cells_where;
using pattern_test::coverage_radius;
using pattern_test::expect_linked;
using pattern_test::neighbour_edges;

constexpr double kCell = 0.01;
constexpr double kSpacing = 0.03;
constexpr double kDeg = M_PI / 180.0;

CellDomain make(const std::vector<Eigen::Vector2i>& jk) {
  return CellDomain(jk, kCell, kCell, Eigen::Vector2d::Zero(), neighbour_edges(jk));
}

std::vector<int> cells_of(const std::vector<Step>& steps) {
  std::vector<int> out;
  for (const Step& s : steps) out.push_back(s.cell);
  return out;
}

CellDomain rectangle() {
  return make(cells_where(0.40, 0.20, kCell, [](double, double) { return true; }));
}

// L: a 0.3 x 0.1 bar along u and a 0.1 x 0.3 bar along v sharing the corner at the origin.
CellDomain l_shape() {
  return make(cells_where(0.30, 0.30, kCell, [](double u, double v) { return u < 0.1 || v < 0.1; }));
}

// A 0.3 x 0.3 square with a 0.1 x 0.1 hole in the middle: no scan direction crosses it only twice.
CellDomain frame() {
  return make(cells_where(0.30, 0.30, kCell, [](double u, double v) {
    return !(u > 0.1 && u < 0.2 && v > 0.1 && v < 0.2);
  }));
}

CellDomain disc(double radius) {
  return make(cells_where(2 * radius, 2 * radius, kCell, [=](double u, double v) {
    return std::hypot(u - radius, v - radius) <= radius;
  }));
}

TEST(ScanDirection, RectangleLinesAlongTheLongSideAreValidAndCoverTheWidth) {
  const CellDomain d = rectangle();
  const LineScan along_u = scan_direction(d, kSpacing, 0.0);
  EXPECT_TRUE(along_u.check.valid());
  EXPECT_EQ(along_u.check.lines, 7);  // centres span 0.19 m: ceil(0.19 / 0.03)
  const LineScan along_v = scan_direction(d, kSpacing, 90 * kDeg);
  EXPECT_TRUE(along_v.check.valid());
  EXPECT_EQ(along_v.check.lines, 13);  // ceil(0.39 / 0.03)
  for (const auto& runs : along_u.runs) {
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_NEAR(runs[0].t_max - runs[0].t_min, 0.39, 1e-9);
  }
}

TEST(ScanDirection, LShapeFailsAcrossTheNotchAndPassesAlongTheArms) {
  const CellDomain d = l_shape();
  const LineScan across_notch = scan_direction(d, kSpacing, 135 * kDeg);
  EXPECT_FALSE(across_notch.check.valid());
  EXPECT_GT(across_notch.check.breaks, 0);
  EXPECT_TRUE(scan_direction(d, kSpacing, 0.0).check.valid());
  EXPECT_TRUE(scan_direction(d, kSpacing, 90 * kDeg).check.valid());
  EXPECT_TRUE(scan_direction(d, kSpacing, 45 * kDeg).check.valid());
}

TEST(ScanDirection, SlantedLinesOverAStaircaseBoundaryAreNotBroken) {
  // A disc's boundary is a staircase of cells; no direction may see spurious extra crossings there.
  const CellDomain d = disc(0.15);
  for (int deg = 0; deg < 180; deg += 5) EXPECT_TRUE(scan_direction(d, kSpacing, deg * kDeg).check.valid()) << deg;
}

TEST(ScanDirection, FrameBreaksInEveryDirection) {
  const CellDomain d = frame();
  for (int deg = 0; deg < 180; deg += 15) EXPECT_GT(scan_direction(d, kSpacing, deg * kDeg).check.breaks, 0) << deg;
}

TEST(Raster, RectanglePassesAreSpacingApartAndCoverEveryCellWithinHalfASpacing) {
  const CellDomain d = rectangle();
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  EXPECT_EQ(r.passes, 7);
  EXPECT_EQ(r.pieces, 1);
  EXPECT_EQ(r.detours, 0);
  expect_linked(d, cells_of(r.steps));
  EXPECT_LE(coverage_radius(d, cells_of(r.steps)), 0.5 * kSpacing + 1e-9);
  EXPECT_EQ(count_uncovered(d, r.steps, 0.5 * kSpacing), 0);

  std::map<int, std::vector<double>> v_of_pass;  // v of each pass's own cells (not the connecting moves)
  for (const Step& s : r.steps)
    if (!s.connecting) v_of_pass[s.pass].push_back(d.uv(s.cell).y());
  ASSERT_EQ(v_of_pass.size(), 7u);
  double previous = NAN;
  for (const auto& [pass, vs] : v_of_pass) {
    const auto [lo, hi] = std::minmax_element(vs.begin(), vs.end());
    EXPECT_NEAR(*lo, *hi, 1e-12) << "pass " << pass << " is straight";
    EXPECT_EQ(vs.size(), 40u) << "pass " << pass << " runs the whole length";
    if (!std::isnan(previous)) {
      EXPECT_NEAR(*lo - previous, kSpacing, 1e-9);
    }
    previous = *lo;
  }
}

TEST(Raster, PassesAlternateAndConnectAlongTheBoundary) {
  const CellDomain d = rectangle();
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    if (!r.steps[i].connecting) continue;
    const double u = d.uv(r.steps[i].cell).x();
    EXPECT_TRUE(std::abs(u - 0.005) < 1e-9 || std::abs(u - 0.395) < 1e-9) << "connecting move off the boundary";
  }
  // Pass 0 runs toward +u, pass 1 back toward -u.
  std::vector<double> u0, u1;
  for (const Step& s : r.steps) {
    if (s.connecting) continue;
    if (s.pass == 0) u0.push_back(d.uv(s.cell).x());
    if (s.pass == 1) u1.push_back(d.uv(s.cell).x());
  }
  EXPECT_TRUE(std::is_sorted(u0.begin(), u0.end()));
  EXPECT_TRUE(std::is_sorted(u1.rbegin(), u1.rend()));
  EXPECT_FALSE(u1.empty());
}

TEST(Raster, DiagonalPassesStepThroughFourNeighbours) {
  const CellDomain d = rectangle();
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 30 * kDeg));
  expect_linked(d, cells_of(r.steps));
  EXPECT_EQ(r.detours, 0);
}

TEST(Raster, RoutesAroundLinksMissingFromG) {
  // A wall across the middle of the rectangle: rows 9 and 10 are not linked for j < 30.
  const auto jk = cells_where(0.40, 0.20, kCell, [](double, double) { return true; });
  std::vector<std::pair<int, int>> edges;
  for (const auto& [a, b] : neighbour_edges(jk)) {
    const bool across_wall = std::min(jk[a].y(), jk[b].y()) == 9 && jk[a].y() != jk[b].y() && jk[a].x() < 30;
    if (!across_wall) edges.emplace_back(a, b);
  }
  const CellDomain d(jk, kCell, kCell, Eigen::Vector2d::Zero(), edges);
  EXPECT_EQ(d.num_active(), d.size());
  for (double deg : {0.0, 90.0, 60.0}) {
    const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, deg * kDeg));
    expect_linked(d, cells_of(r.steps));
  }
}

TEST(Raster, LeavesOutCellsNotConnectedInG) {
  auto jk = cells_where(0.20, 0.10, kCell, [](double, double) { return true; });
  auto edges = neighbour_edges(jk);
  jk.emplace_back(30, 30);  // an island with no link
  const CellDomain d(jk, kCell, kCell, Eigen::Vector2d::Zero(), edges);
  EXPECT_EQ(d.num_active(), d.size() - 1);
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  for (const Step& s : r.steps) EXPECT_NE(s.cell, d.size() - 1);
}

TEST(Raster, FrameIsSplitIntoMonotonePiecesLinkedInOrder) {
  const CellDomain d = frame();
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  EXPECT_EQ(r.pieces, 4);  // below the hole, its two sides, above it
  expect_linked(d, cells_of(r.steps));
  EXPECT_LE(coverage_radius(d, cells_of(r.steps)), 0.5 * kSpacing + 1e-9);
}

TEST(Spiral, SeparationOnADiscIsTheSpacing) {
  const double radius = 0.2;
  const CellDomain d = disc(radius);
  const SpiralSteps s = spiral_steps(d, kSpacing, false);
  EXPECT_EQ(s.breaks, 0);
  EXPECT_EQ(s.detours, 0);
  expect_linked(d, cells_of(s.steps));
  EXPECT_EQ(count_uncovered(d, s.steps, 0.5 * kSpacing), 0);
  std::vector<Eigen::Vector2d> points;
  for (const Step& st : s.steps) points.push_back(d.uv(st.cell));
  const double separation = pattern_test::spiral_separation(points, s.centre, kSpacing, radius - kSpacing);
  EXPECT_NEAR(separation, kSpacing, 0.02 * kSpacing);
  EXPECT_GE(s.passes, static_cast<int>(radius / kSpacing));
}

TEST(DualSpiral, GoesInAlongOneArmAndOutAlongTheOtherSpacingApart) {
  const double radius = 0.3;  // four turns per arm for the fit
  const CellDomain d = disc(radius);
  const SpiralSteps s = spiral_steps(d, kSpacing, true);
  EXPECT_EQ(s.breaks, 0);
  expect_linked(d, cells_of(s.steps));
  EXPECT_EQ(count_uncovered(d, s.steps, 0.5 * kSpacing), 0);
  std::vector<Eigen::Vector2d> points;
  for (const Step& st : s.steps) points.push_back(d.uv(st.cell));
  const auto nearest = std::min_element(points.begin(), points.end(), [&](const auto& a, const auto& b) {
    return (a - s.centre).norm() < (b - s.centre).norm();
  });
  EXPECT_LT((*nearest - s.centre).norm(), kCell);
  const std::vector<Eigen::Vector2d> in(points.begin(), nearest), out(nearest, points.end());
  // Each arm has 2 * spacing between its own turns; the other arm runs half way between them.
  EXPECT_NEAR(pattern_test::spiral_separation(in, s.centre, kSpacing, radius - 2 * kSpacing), 2 * kSpacing,
              0.02 * 2 * kSpacing);
  EXPECT_NEAR(pattern_test::spiral_separation(out, s.centre, kSpacing, radius - 2 * kSpacing), 2 * kSpacing,
              0.02 * 2 * kSpacing);
  // Start and end are both on the rim.
  EXPECT_GT((points.front() - s.centre).norm(), radius - kSpacing);
  EXPECT_GT((points.back() - s.centre).norm(), radius - kSpacing);
}

TEST(Spiral, DoesNotFitALongRectangle) {
  const CellDomain d = make(cells_where(0.45, 0.15, kCell, [](double, double) { return true; }));
  const SpiralSteps s = spiral_steps(d, kSpacing, false);
  EXPECT_GT(s.breaks, 0);
  expect_linked(d, cells_of(s.steps));  // still one linked path, for display
}

TEST(CellDomain, RejectsAnEdgeOutsideTheGrid) {
  const auto jk = cells_where(0.05, 0.05, kCell, [](double, double) { return true; });
  EXPECT_THROW(CellDomain(jk, kCell, kCell, Eigen::Vector2d::Zero(), {{0, 99}}), InvalidInputError);
}

}  // namespace
}  // namespace freecover::pattern_detail
