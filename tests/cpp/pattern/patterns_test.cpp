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
  // Along a grid axis the lines sit on rows of cell centres, 3 rows apart, the outer ones at most one row
  // (omega/2 rounded down) inside the outer rows: 40 columns need 14 (13 centred lines 0.03 apart would
  // run between columns, and their cells would leave the outer column 2 cm from the nearest pass).
  EXPECT_EQ(along_v.check.lines, 14);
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
  EXPECT_TRUE(uncovered_cells(d, pass_segments(d, r.steps, 0.0), 0.5 * kSpacing).empty());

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
  EXPECT_TRUE(uncovered_cells(d, pass_segments(d, s.steps, 0.0), 0.5 * kSpacing).empty());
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
  EXPECT_TRUE(uncovered_cells(d, pass_segments(d, s.steps, 0.0), 0.5 * kSpacing).empty());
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

// A 0.40 x 0.20 m body whose rows end raggedly on both sides (one to four cells in or out, a fixed
// pseudo-random draw per row), with a 0.04 x 0.03 m hole and a concave notch cut into the top edge.
CellDomain jagged(unsigned seed) {
  std::vector<int> left(20), right(20);
  pattern_test::Draws draw{seed};
  for (int k = 0; k < 20; ++k) {
    left[k] = 2 + draw(4);
    right[k] = 36 + draw(4);
  }
  return make(cells_where(0.40, 0.20, kCell, [&](double u, double v) {
    const int j = static_cast<int>(u / kCell), k = static_cast<int>(v / kCell);
    const bool hole = u > 0.12 && u < 0.16 && v > 0.08 && v < 0.11;
    const bool notch = u > 0.24 && u < 0.30 && v > 0.14;
    return j >= left[k] && j <= right[k] && !hole && !notch;
  }));
}

// Brute force: cells farther than radius from every segment between consecutive on-pass steps of one pass.
std::vector<int> brute_uncovered(const CellDomain& d, const std::vector<Step>& steps, double radius) {
  std::vector<int> out;
  for (int c = 0; c < d.size(); ++c) {
    if (!d.active(c)) continue;
    bool covered = false;
    for (std::size_t i = 0; i < steps.size() && !covered; ++i) {
      if (steps[i].connecting) continue;
      const bool joined = i + 1 < steps.size() && !steps[i + 1].connecting && steps[i + 1].pass == steps[i].pass;
      const std::vector<Eigen::Vector2d> seg{d.uv(steps[i].cell), d.uv(steps[joined ? i + 1 : i].cell)};
      covered = distance_to_polyline(d.uv(c), seg) <= radius + 1e-12;
    }
    if (!covered) out.push_back(c);
  }
  return out;
}

TEST(Raster, PassesOnJaggedDomainsStayOnTheirOwnRowAndNeverRetraceACell) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    const CellDomain d = jagged(seed);
    for (double deg : {0.0, 90.0}) {
      const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, deg * kDeg));
      expect_linked(d, cells_of(r.steps));
      std::map<int, std::vector<int>> cells_of_pass;
      for (std::size_t i = 0; i < r.steps.size(); ++i) {
        const Step& s = r.steps[i];
        if (s.connecting) continue;
        cells_of_pass[s.pass].push_back(s.cell);
        if (i == 0 || r.steps[i - 1].connecting || r.steps[i - 1].pass != s.pass) continue;
        const Eigen::Vector2i step = d.grid_position(s.cell) - d.grid_position(r.steps[i - 1].cell);
        // Along u for 0 deg, along v for 90 deg: no perpendicular one-cell step on a pass.
        EXPECT_EQ(deg == 0.0 ? step.y() : step.x(), 0) << "seed " << seed << " deg " << deg << " step " << i;
      }
      for (auto& [pass, cells] : cells_of_pass) {
        std::sort(cells.begin(), cells.end());
        EXPECT_EQ(std::adjacent_find(cells.begin(), cells.end()), cells.end())
            << "seed " << seed << " deg " << deg << ": pass " << pass << " visits a cell twice";
      }
    }
  }
}

// Steps of the shortest path from a to b in G (breadth-first), -1 if none.
int distance_in_g(const CellDomain& d, int a, int b) {
  std::vector<int> dist(d.size(), -1);
  std::vector<int> queue{a};
  dist[a] = 0;
  for (std::size_t head = 0; head < queue.size(); ++head)
    for (int next : d.links(queue[head]))
      if (next >= 0 && dist[next] < 0) {
        dist[next] = dist[queue[head]] + 1;
        queue.push_back(next);
      }
  return dist[b];
}

TEST(Raster, ConnectingMovesOnJaggedDomainsAreShortestInGAndStraightWherePossible) {
  for (unsigned seed : {7u, 8u, 9u}) {
    const CellDomain d = jagged(seed);
    const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
    int moves = 0;
    for (std::size_t i = 1; i < r.steps.size(); ++i) {
      if (r.steps[i].connecting || !r.steps[i - 1].connecting) continue;
      std::size_t a = i - 1;
      while (a > 0 && r.steps[a].connecting) --a;
      EXPECT_EQ(static_cast<int>(i - a), distance_in_g(d, r.steps[a].cell, r.steps[i].cell)) << seed << " step " << i;
      // A move between two cells of one column (or one row) free of obstacles is a straight line.
      const Eigen::Vector2i delta = d.grid_position(r.steps[i].cell) - d.grid_position(r.steps[a].cell);
      if (delta.x() == 0 && static_cast<int>(i - a) == std::abs(delta.y()))
        for (std::size_t k = a + 1; k < i; ++k) EXPECT_EQ(d.grid_position(r.steps[k].cell).x(), d.grid_position(r.steps[a].cell).x());
      ++moves;
    }
    EXPECT_GT(moves, 3);
  }
}

TEST(Coverage, UncoveredCellsAgreeWithBruteForceOnJaggedDomains) {
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell);
  for (unsigned seed : {1u, 2u, 3u}) {
    const CellDomain d = jagged(seed);
    for (double deg : {0.0, 90.0, 30.0}) {
      const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, deg * kDeg));
      EXPECT_EQ(uncovered_cells(d, pass_segments(d, r.steps, 0.0), radius), brute_uncovered(d, r.steps, radius)) << seed << " " << deg;
      EXPECT_EQ(uncovered_cells(d, pass_segments(d, r.steps, 0.0), 0.5 * kSpacing), brute_uncovered(d, r.steps, 0.5 * kSpacing));
    }
  }
}

TEST(Coverage, PlateIsCoveredWithinHalfASpacingAndItsEdgeRowsByTheOuterPasses) {
  // The corner example's flat 0.45 x 0.31 m plate: 31 rows, omega 3 rows; the outer lines must sit
  // within omega/2 of the first and last rows.
  const CellDomain d = make(cells_where(0.45, 0.31, kCell, [](double, double) { return true; }));
  for (double deg : {0.0, 90.0}) {
    const LineScan scan = scan_direction(d, kSpacing, deg * kDeg);
    const RasterSteps r = raster_steps(d, scan);
    EXPECT_TRUE(uncovered_cells(d, pass_segments(d, r.steps, 0.0), 0.5 * kSpacing).empty()) << deg;
    EXPECT_EQ(r.detours, 0);
    EXPECT_LE(scan.spacing, kSpacing + 1e-12);
  }
}

TEST(Coverage, ANarrowSpurBetweenTwoPassesIsReported) {
  // A one-cell spur along u at row 8 reaching 0.2 m past the body's end: the passes on rows 7 and 10
  // end with the body (no stair step onto the spur), so the spur's far cells are reported.
  const CellDomain d = make(cells_where(0.60, 0.20, kCell, [](double u, double v) {
    return u < 0.40 || (v > 0.08 && v < 0.09);
  }));
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell);
  const std::vector<int> missed = uncovered_cells(d, pass_segments(d, r.steps, 0.0), radius);
  ASSERT_FALSE(missed.empty());
  for (int c : missed) {
    EXPECT_EQ(d.grid_position(c).y(), 8);
    EXPECT_GT(d.uv(c).x(), 0.40);
  }
  EXPECT_EQ(missed, brute_uncovered(d, r.steps, radius));
}

TEST(Coverage, TheRunOutCoversARowThatJutsPastThePassEnds) {
  // Row 8 (between the passes on rows 7 and 10) runs three cells past the body's end at u = 0.40 m.
  const CellDomain d = make(cells_where(0.50, 0.20, kCell, [](double u, double v) {
    return u < 0.40 || (v > 0.08 && v < 0.09 && u < 0.43);
  }));
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell);
  const std::vector<int> without = uncovered_cells(d, pass_segments(d, r.steps, 0.0), radius);
  ASSERT_FALSE(without.empty());
  for (int c : without) EXPECT_EQ(d.grid_position(c).y(), 8);
  EXPECT_TRUE(uncovered_cells(d, pass_segments(d, r.steps, 0.03), radius).empty());
  // The run-out counts along the pass's own line only: 1 cm does not reach the cells 2-3 cm out.
  EXPECT_FALSE(uncovered_cells(d, pass_segments(d, r.steps, 0.01), radius).empty());
}

TEST(Coverage, DiscsAreCoveredWithTheRunOutInEveryAxisDirection) {
  for (double radius_m : {0.1, 0.15, 0.22}) {
    const CellDomain d = disc(radius_m);
    for (double deg : {0.0, 90.0}) {
      const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, deg * kDeg));
      const std::vector<int> missed = uncovered_cells(d, pass_segments(d, r.steps, 0.5 * 0.06),
                                                      0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell));
      EXPECT_TRUE(missed.empty()) << radius_m << " m, " << deg << " deg: " << missed.size() << " cells";
    }
  }
}

// A 0.40 x 0.24 m body whose rows end raggedly on the right (zero to six cells out, a fixed pseudo-random
// draw per row) and whose columns end raggedly at the top: rows between two scan lines jut past both.
CellDomain ragged(unsigned seed) {
  std::vector<int> right(24), top(40);
  pattern_test::Draws draw{seed};
  for (int& r : right) r = 32 + draw(7);
  for (int& t : top) t = 17 + draw(7);
  return make(cells_where(0.40, 0.24, kCell, [&](double u, double v) {
    const int j = static_cast<int>(u / kCell), k = static_cast<int>(v / kCell);
    return j <= right[k] && k <= top[j];
  }));
}

TEST(Coverage, PassEndsRunOutAlongTheirOwnLineToCoverARaggedBoundary) {
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell), run_out = 0.03;
  int missed_before = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    const CellDomain d = ragged(seed);
    for (double deg : {0.0, 90.0}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(deg) + " deg");
      const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, deg * kDeg));
      std::vector<PassEnd> ends = pass_ends(d, r.steps, run_out);
      missed_before += static_cast<int>(uncovered_cells(d, pass_segments(d, r.steps, ends), radius).size());
      extend_ends_to_cover(d, r.steps, radius, run_out + 2 * kSpacing, ends);
      EXPECT_TRUE(uncovered_cells(d, pass_segments(d, r.steps, ends), radius).empty());
      for (const PassEnd& end : ends) {
        EXPECT_GE(end.length, run_out);
        EXPECT_LE(end.length, run_out + 2 * kSpacing);
        // Along the pass's own scan line: u for 0 deg, v for 90 deg.
        EXPECT_NEAR(std::abs(end.direction.dot(deg == 0.0 ? Eigen::Vector2d::UnitX() : Eigen::Vector2d::UnitY())),
                    1.0, 1e-12);
      }
      // The lengthened run-outs are what covers: a brute-force check over every cell agrees.
      for (int c = 0; c < d.size(); ++c) {
        if (!d.active(c)) continue;
        double nearest = INFINITY;
        for (const Segment& seg : pass_segments(d, r.steps, ends))
          nearest = std::min(nearest, distance_to_polyline(d.uv(c), {seg.first, seg.second}));
        EXPECT_LE(nearest, radius + 1e-12) << "cell " << c;
      }
    }
  }
  EXPECT_GT(missed_before, 0);  // the default run-out alone leaves cells of the juts uncovered
}

TEST(Coverage, ALonePassStepIsDoubledAndRunsOutAlongItsLineBothWays) {
  // Lines along u; on the first pass's row, cell j = 10 is linked to neither neighbour along the row, so the
  // pass reaches it by a detour and leaves it by another: a piece of one cell, which no segment sprays.
  const auto jk = cells_where(0.40, 0.20, kCell, [](double, double) { return true; });
  const int row = jk[raster_steps(make(jk), scan_direction(make(jk), kSpacing, 0.0)).steps.front().cell].y();
  std::vector<std::pair<int, int>> edges;
  for (const auto& [a, b] : neighbour_edges(jk)) {
    const bool cut = jk[a].y() == row && jk[b].y() == row && (std::min(jk[a].x(), jk[b].x()) == 9 || std::min(jk[a].x(), jk[b].x()) == 10);
    if (!cut) edges.emplace_back(a, b);
  }
  const CellDomain d(jk, kCell, kCell, Eigen::Vector2d::Zero(), edges);
  std::vector<Step> steps = raster_steps(d, scan_direction(d, kSpacing, 0.0)).steps;
  const auto lone = [&](const std::vector<Step>& s) {
    std::vector<std::size_t> at;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (!s[i].connecting && jk[s[i].cell] == Eigen::Vector2i(10, row)) at.push_back(i);
    return at;
  };
  ASSERT_EQ(lone(steps).size(), 1u);
  const std::size_t i = lone(steps).front();
  ASSERT_TRUE(steps[i - 1].connecting && steps[i + 1].connecting);
  const auto ends_at = [](const std::vector<PassEnd>& ends, std::size_t step) {
    return std::count_if(ends.begin(), ends.end(), [&](const PassEnd& e) { return e.step == step; });
  };
  EXPECT_EQ(ends_at(pass_ends(d, steps, 0.03), i), 0);  // before: no end, so no run-out sprays it

  const std::size_t before = steps.size();
  EXPECT_EQ(double_lone_steps(steps), 1);
  ASSERT_EQ(steps.size(), before + 1);
  ASSERT_EQ(lone(steps), (std::vector<std::size_t>{i, i + 1}));
  const std::vector<PassEnd> ends = pass_ends(d, steps, 0.03);
  ASSERT_EQ(ends_at(ends, i), 1);
  ASSERT_EQ(ends_at(ends, i + 1), 1);
  for (const PassEnd& e : ends) {
    if (e.step != i && e.step != i + 1) continue;
    // Outward along the row (the pass runs toward +u or -u): back at the piece's start, on at its end.
    EXPECT_NEAR(std::abs(e.direction.x()), 1.0, 1e-12);
    EXPECT_TRUE(steps[e.inner].pass == steps[i].pass && !steps[e.inner].connecting);
    EXPECT_EQ(jk[steps[e.inner].cell].y(), row);
  }
  const auto& first = *std::find_if(ends.begin(), ends.end(), [&](const PassEnd& e) { return e.step == i; });
  const auto& last = *std::find_if(ends.begin(), ends.end(), [&](const PassEnd& e) { return e.step == i + 1; });
  EXPECT_NEAR(first.direction.dot(last.direction), -1.0, 1e-12);
}

// The cell of column j on a one-row grid's cells `jk`, or -1.
int row_cell(const std::vector<Eigen::Vector2i>& jk, int j) {
  const auto it = std::find(jk.begin(), jk.end(), Eigen::Vector2i(j, 0));
  return it == jk.end() ? -1 : static_cast<int>(it - jk.begin());
}

// On a one-row grid: pass 0 sprays cells 0-2, then detours (connecting) through 3-5 to a lone step at 6.
std::vector<Step> detour_to_six(const std::vector<Eigen::Vector2i>& jk) {
  std::vector<Step> steps;
  for (int j = 0; j <= 6; ++j) steps.push_back({row_cell(jk, j), 0, j >= 3 && j <= 5});
  return steps;
}

// The doubled lone step of ALonePassStepIsDoubledAndRunsOutAlongItsLineBothWays sprays across its own cell
// only (its neighbours on the row lie on its pass's other pieces): each end half a cell, the rest of its
// run-out spray off; the other ends spray all of theirs, and no cell is left uncovered that was covered.
TEST(Coverage, ALoneStepSpraysAcrossItsCellOnlyAndStaysCovered) {
  const auto jk = cells_where(0.40, 0.20, kCell, [](double, double) { return true; });
  const int row = jk[raster_steps(make(jk), scan_direction(make(jk), kSpacing, 0.0)).steps.front().cell].y();
  std::vector<std::pair<int, int>> edges;
  for (const auto& [a, b] : neighbour_edges(jk)) {
    const int left = std::min(jk[a].x(), jk[b].x());
    if (!(jk[a].y() == row && jk[b].y() == row && (left == 9 || left == 10))) edges.emplace_back(a, b);
  }
  const CellDomain d(jk, kCell, kCell, Eigen::Vector2d::Zero(), edges);
  std::vector<Step> steps = raster_steps(d, scan_direction(d, kSpacing, 0.0)).steps;
  ASSERT_EQ(double_lone_steps(steps), 1);
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell), run_out = 0.03;
  std::vector<PassEnd> ends = pass_ends(d, steps, run_out);
  const std::vector<int> before = uncovered_cells(d, pass_segments(d, steps, ends), radius);
  trim_lone_sprays(d, steps, radius, kCell, kCell, ends);
  int lone = 0;
  for (const PassEnd& e : ends) {
    EXPECT_EQ(e.length, run_out);
    if (jk[steps[e.step].cell] == Eigen::Vector2i(10, row) && !steps[e.step].connecting) {
      ++lone;
      EXPECT_NEAR(e.sprayed, 0.5 * kCell, 1e-12);
    } else {
      EXPECT_EQ(e.sprayed, run_out);
    }
  }
  EXPECT_EQ(lone, 2);
  EXPECT_EQ(uncovered_cells(d, pass_segments(d, steps, ends), radius), before);
}

// A lone step whose row is cut short past it: a cell on its row that only its run-out reaches (no other
// pass within the radius) keeps that end sprayed as far as the cell needs, and it stays covered.
TEST(Coverage, ALoneStepsSprayReachesACellOnlyItsRunOutCovers) {
  // One row along u, cells 0-2 then 6-8: the lone step at 6 (pass 0 reaches it by a detour through 3-5, which
  // are not on any pass) sprays on toward 7-8 as the coverage needs.
  const auto jk = cells_where(0.09, 0.01, kCell, [](double, double) { return true; });
  const CellDomain d = make(jk);
  std::vector<Step> steps = detour_to_six(jk);
  ASSERT_EQ(double_lone_steps(steps), 1);
  const double radius = 0.5 * kCell, run_out = 0.03;
  std::vector<PassEnd> ends = pass_ends(d, steps, run_out);
  const std::vector<int> before = uncovered_cells(d, pass_segments(d, steps, ends), radius);
  trim_lone_sprays(d, steps, radius, kCell, kCell, ends);
  EXPECT_EQ(uncovered_cells(d, pass_segments(d, steps, ends), radius), before);
  const auto run_out_end = std::find_if(ends.begin(), ends.end(), [&](const PassEnd& e) { return e.step == 7; });
  ASSERT_NE(run_out_end, ends.end());
  EXPECT_GT(run_out_end->sprayed, 0.5 * kCell);  // on toward cells 7 and 8
  EXPECT_LE(run_out_end->sprayed, run_out);
}

TEST(Coverage, ALoneStepAtItsPassEndRunsInAndOutAlongOneLine) {
  // A row along u: pass 0 sprays cells 0-2, detours (connecting) to cell 6 and ends there, then connects
  // to pass 1. The lone step has its pass on one side only: both its ends run along the row, one back
  // toward cells 0-2 (the lead-in), one on past it (the run-out), so its stroke crosses the cell at speed.
  const auto jk = cells_where(0.10, 0.01, kCell, [](double, double) { return true; });
  const CellDomain d = make(jk);
  const auto at = [&](int j) { return row_cell(jk, j); };
  std::vector<Step> steps = detour_to_six(jk);
  steps.push_back({at(7), 1, true});
  ASSERT_EQ(double_lone_steps(steps), 1);
  const std::vector<PassEnd> ends = pass_ends(d, steps, 0.03);
  const auto end_at = [&](std::size_t step) {
    return std::find_if(ends.begin(), ends.end(), [&](const PassEnd& e) { return e.step == step; });
  };
  ASSERT_NE(end_at(6), ends.end());  // the lead-in into the lone cell
  ASSERT_NE(end_at(7), ends.end());  // its run-out
  EXPECT_NEAR(end_at(6)->direction.x(), -1.0, 1e-12);  // back toward the pass's first piece
  EXPECT_NEAR(end_at(7)->direction.x(), 1.0, 1e-12);   // on, away from it
  EXPECT_EQ(end_at(6)->sign, -1);
  EXPECT_EQ(end_at(7)->sign, 1);
}

TEST(Coverage, ASpurLongerThanTheLongestRunOutStaysUncovered) {
  // The spur of ANarrowSpurBetweenTwoPassesIsReported, 0.2 m long: the pass on row 7 may run out at most
  // 2 spacings past the overshoot, which covers the spur's first cells and no more.
  const CellDomain d = make(cells_where(0.60, 0.20, kCell, [](double u, double v) {
    return u < 0.40 || (v > 0.08 && v < 0.09);
  }));
  const RasterSteps r = raster_steps(d, scan_direction(d, kSpacing, 0.0));
  const double radius = 0.5 * kSpacing + 0.5 * std::hypot(kCell, kCell), run_out = 0.03;
  std::vector<PassEnd> ends = pass_ends(d, r.steps, run_out);
  const std::vector<int> before = uncovered_cells(d, pass_segments(d, r.steps, ends), radius);
  extend_ends_to_cover(d, r.steps, radius, run_out + 2 * kSpacing, ends);
  const std::vector<int> after = uncovered_cells(d, pass_segments(d, r.steps, ends), radius);
  ASSERT_FALSE(after.empty());
  EXPECT_LT(after.size(), before.size());
  for (int c : after) {
    EXPECT_EQ(d.grid_position(c).y(), 8);
    EXPECT_GT(d.uv(c).x(), 0.40 + run_out + 2 * kSpacing);
  }
}

TEST(CellDomain, RejectsAnEdgeOutsideTheGrid) {
  const auto jk = cells_where(0.05, 0.05, kCell, [](double, double) { return true; });
  EXPECT_THROW(CellDomain(jk, kCell, kCell, Eigen::Vector2d::Zero(), {{0, 99}}), InvalidInputError);
}

}  // namespace
}  // namespace freecover::pattern_detail
