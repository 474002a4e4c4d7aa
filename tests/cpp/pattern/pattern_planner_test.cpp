// PatternPlanner on uv grids of real meshes: flat domains, the cone of the paper's Fig. 11(b), and the
// spacing measured on a curved surface against plane slicing (the paper's Fig. 1(a)).
#include <freecover/error.hpp>
#include <freecover/geometry/mesh_index.hpp>
#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/surface/uv_grid.hpp>
#include <freecover/surface/uv_map.hpp>

#include "pattern/pattern_test_util.hpp"
#include "surface/analytic_surfaces.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <set>

namespace freecover {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kCell = 0.01;
constexpr double kSpacing = 0.03;

/// A mesh, its index and a uv grid built on it (the grid refers to the index).
struct Scene {
  std::unique_ptr<MeshIndex> mesh;
  std::unique_ptr<UvGrid> grid;
};

Scene scene_from(const Vertices& v, const Faces& f, const UvMap& map) {
  Scene s;
  s.mesh = std::make_unique<MeshIndex>(v, f);
  s.grid = std::make_unique<UvGrid>(*s.mesh, map, kCell, kCell);
  return s;
}

Scene analytic_scene(const testing::AnalyticSurface& surface) {
  UvMap map;
  map.type = surface.type;
  map.frame = surface.frame;
  map.vertex_uv = surface.uv;
  return scene_from(surface.vertices, surface.faces, map);
}

/// A flat mesh in z = 0 over the squares (side `square`) of [0, w] x [0, h] that `keep` accepts; uv = (x, y).
Scene flat_scene(double w, double h, double square, const std::function<bool(double x, double y)>& keep) {
  const int nx = static_cast<int>(std::round(w / square)), ny = static_cast<int>(std::round(h / square));
  Vertices v((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) v.row(j * (nx + 1) + i) << i * square, j * square, 0.0;
  std::vector<Eigen::Vector3i> tris;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (!keep((i + 0.5) * square, (j + 0.5) * square)) continue;
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      tris.emplace_back(a, b, c);
      tris.emplace_back(a, c, d);
    }
  Faces f(tris.size(), 3);
  for (std::size_t t = 0; t < tris.size(); ++t) f.row(t) = tris[t].transpose();
  UvMap map;
  map.vertex_uv = v.leftCols<2>();
  return scene_from(v, f, map);
}

void expect_linked_neighbours(const UvGrid& grid, const std::vector<std::pair<int, int>>& edges,
                              const std::vector<Waypoint>& waypoints) {
  std::set<std::pair<int, int>> g;
  for (auto [a, b] : edges) g.insert({std::min(a, b), std::max(a, b)});
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    const int a = waypoints[i - 1].cell, b = waypoints[i].cell;
    if (a == b) continue;  // a lone pass step doubled (double_lone_steps): the same cell twice
    const std::vector<int> n = grid.neighbours(a);
    ASSERT_TRUE(std::find(n.begin(), n.end(), b) != n.end()) << "waypoints " << i - 1 << ", " << i << " not neighbours";
    ASSERT_TRUE(g.count({std::min(a, b), std::max(a, b)})) << "waypoints " << i - 1 << ", " << i << " not linked in G";
  }
}

PatternResult plan(const UvGrid& grid, PatternOptions options, std::vector<std::pair<int, int>> edges = {}) {
  if (edges.empty()) edges = all_neighbour_edges(grid);
  return PatternPlanner(grid, edges, options).plan();
}

TEST(PatternPlanner, RasterOnARectangularDomainMapsCellCentresTo3D) {
  const Scene s = flat_scene(0.4, 0.2, 0.05, [](double, double) { return true; });
  PatternOptions o;
  o.spacing = kSpacing;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.direction, 0.0, 1e-12);  // lines along the long side: fewest passes
  EXPECT_EQ(r.passes, 7);
  EXPECT_EQ(r.breaks, 0);
  EXPECT_EQ(r.uncovered, 0);
  ASSERT_EQ(r.direction_checks.size(), 1u);  // the direction with the fewest lines passes: no more tests
  EXPECT_TRUE(r.direction_checks.front().valid());
  expect_linked_neighbours(*s.grid, all_neighbour_edges(*s.grid), r.waypoints);
  for (const Waypoint& w : r.waypoints) {
    const UvCell& c = s.grid->cell(w.cell);
    EXPECT_EQ(w.uv, c.uv);
    EXPECT_NEAR((w.point - Eigen::Vector3d(w.uv.x(), w.uv.y(), 0.0)).norm(), 0.0, 1e-9);
    EXPECT_NEAR(std::abs(w.normal.z()), 1.0, 1e-12);
    EXPECT_EQ(w.face, c.face);
  }
}

TEST(PatternPlanner, ASpacingBetweenWholeRowsIsRoundedDownAndSaidSoAndCoverageUsesItsRadius) {
  const Scene s = flat_scene(0.4, 0.2, 0.05, [](double, double) { return true; });
  PatternOptions o;
  o.spacing = 0.025;  // 2.5 rows of 1 cm cells
  o.direction = 0.0;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NE(r.note.find("rounded down to whole rows"), std::string::npos) << r.note;
  EXPECT_EQ(r.passes, 10);  // rows 0..19, lines 2 rows apart, the outer ones on rows 1 and 19
  EXPECT_NEAR(r.coverage_radius, 0.0125 + 0.5 * std::hypot(s.grid->du(), s.grid->dv()), 1e-12);
  EXPECT_TRUE(r.uncovered_cells.empty());
}

TEST(PatternPlanner, ConsecutiveWaypointsFollowGWhereLinksAreMissing) {
  const Scene s = flat_scene(0.4, 0.2, 0.05, [](double, double) { return true; });
  std::vector<std::pair<int, int>> edges;
  for (auto [a, b] : all_neighbour_edges(*s.grid)) {  // cut every vertical link in the middle row except at the ends
    const UvCell &ca = s.grid->cell(a), &cb = s.grid->cell(b);
    if (!(std::min(ca.k, cb.k) == 9 && ca.k != cb.k && ca.j > 1 && ca.j < 38)) edges.emplace_back(a, b);
  }
  for (double deg : {0.0, 90.0, 35.0}) {
    PatternOptions o;
    o.spacing = kSpacing;
    o.direction = deg * kDeg;
    const PatternResult r = plan(*s.grid, o, edges);
    EXPECT_TRUE(r.ok) << r.reason;
    expect_linked_neighbours(*s.grid, edges, r.waypoints);
  }
}

TEST(PatternPlanner, LShapeFailsOneStartDirectionAndIsRotatedToAValidOne) {
  const Scene s = flat_scene(0.3, 0.3, 0.05, [](double x, double y) { return x < 0.1 || y < 0.1; });
  EXPECT_FALSE(check_direction(*s.grid, kSpacing, 135 * kDeg).valid());
  EXPECT_TRUE(check_direction(*s.grid, kSpacing, 0.0).valid());
  PatternOptions o;
  o.spacing = kSpacing;
  o.direction = 135 * kDeg;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_GT(r.direction_checks.size(), 1u);
  EXPECT_FALSE(r.direction_checks.front().valid());
  EXPECT_TRUE(r.direction_checks.back().valid());
  EXPECT_NEAR(r.direction, r.direction_checks.back().direction, 0.0);
  EXPECT_NE(r.note.find("rotated"), std::string::npos) << r.note;
  EXPECT_EQ(r.pieces, 1);

  // Auto tests the fewest-lines direction first: across the notch (135 deg), which fails; then a valid one.
  o.direction.reset();
  const PatternResult a = plan(*s.grid, o);
  ASSERT_TRUE(a.ok) << a.reason;
  ASSERT_GE(a.direction_checks.size(), 2u);
  EXPECT_NEAR(a.direction_checks.front().direction, 135 * kDeg, 1e-9);
  EXPECT_FALSE(a.direction_checks.front().valid());
  EXPECT_TRUE(a.direction_checks.back().valid());
  EXPECT_NEAR(a.direction, 0.0, 1e-12);  // 0 and 90 deg need as many lines: the tie goes to +u
  EXPECT_EQ(a.passes, a.direction_checks.back().lines);
  expect_linked_neighbours(*s.grid, all_neighbour_edges(*s.grid), a.waypoints);
}

TEST(PatternPlanner, DomainWithAHoleIsSplitIntoPiecesAndReported) {
  const Scene s = flat_scene(0.3, 0.3, 0.05, [](double x, double y) {
    return !(x > 0.1 && x < 0.2 && y > 0.1 && y < 0.2);
  });
  PatternOptions o;
  o.spacing = kSpacing;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_GT(r.breaks, 0);
  EXPECT_GE(r.pieces, 3);
  EXPECT_NE(r.note.find("split"), std::string::npos) << r.note;
  EXPECT_EQ(r.uncovered, 0);
  expect_linked_neighbours(*s.grid, all_neighbour_edges(*s.grid), r.waypoints);
}

TEST(PatternPlanner, ConeVerticalRasterIsStraightAtTheSeamAndSpiralsAwayFromIt) {
  // Paper Fig. 11(b): u = r(z) phi, so a scan line u = const is phi = u / r(z): constant at u = 0,
  // and a helix (phi changing monotonically with height) elsewhere.
  const Scene s = analytic_scene(testing::cone());
  PatternOptions o;
  o.spacing = kSpacing;
  o.direction = 90 * kDeg;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.direction, 90 * kDeg, 1e-12);
  std::map<int, std::vector<const Waypoint*>> passes;
  for (const Waypoint& w : r.waypoints)
    if (!w.connecting) passes[w.pass].push_back(&w);
  auto mean_u = [](const std::vector<const Waypoint*>& ws) {
    double sum = 0;
    for (const Waypoint* w : ws) sum += w->uv.x();
    return sum / ws.size();
  };
  auto polar = [](const Waypoint* w) { return std::atan2(w->point.y(), w->point.x()); };
  const auto seam = std::min_element(passes.begin(), passes.end(), [&](const auto& a, const auto& b) {
    return mean_u(a.second) < mean_u(b.second);
  });
  ASSERT_LT(mean_u(seam->second), kSpacing);
  for (const Waypoint* w : seam->second)  // a cell centre lies within du / 2 of the line: phi within du / (2 r)
    EXPECT_NEAR(polar(w), polar(seam->second.front()), kCell / 0.1) << "z " << w->point.z();

  // A pass in the middle of the narrow end's width, away from the slanted sides of the domain.
  const double u_far = 0.1 * M_PI / 2 * 0.6;
  const auto far = std::min_element(passes.begin(), passes.end(), [&](const auto& a, const auto& b) {
    return std::abs(mean_u(a.second) - u_far) < std::abs(mean_u(b.second) - u_far);
  });
  std::vector<const Waypoint*> ws = far->second;
  ASSERT_GT(ws.size(), 20u);
  std::sort(ws.begin(), ws.end(), [](auto a, auto b) { return a->point.z() < b->point.z(); });
  for (std::size_t i = 1; i < ws.size(); ++i) EXPECT_GT(polar(ws[i]), polar(ws[i - 1])) << "z " << ws[i]->point.z();
  EXPECT_GT(polar(ws.back()) - polar(ws.front()), 10 * kDeg);
}

// Length along the surface of the section z = z0 of a SoT wall (found by casting rays along -y)
// between x = a and x = b.
double section_length(const MeshIndex& mesh, double z0, double a, double b) {
  const int n = std::max(2, static_cast<int>(std::abs(b - a) / 0.0005));
  double length = 0;
  Eigen::Vector3d previous;
  for (int i = 0; i <= n; ++i) {
    const double x = a + (b - a) * i / n;
    const auto hit = mesh.first_hit(Eigen::Vector3d(x, 1.0, z0), -Eigen::Vector3d::UnitY());
    EXPECT_TRUE(hit.has_value());
    if (i > 0) length += (hit->point - previous).norm();
    previous = hit->point;
  }
  return length;
}

struct SpacingStats {
  double mean = 0, cv = 0;
};
SpacingStats stats(const std::vector<double>& xs) {
  SpacingStats s;
  for (double x : xs) s.mean += x / xs.size();
  double var = 0;
  for (double x : xs) var += (x - s.mean) * (x - s.mean) / xs.size();
  s.cv = std::sqrt(var) / s.mean;
  return s;
}

TEST(PatternPlanner, PassSpacingOnACurvedSurfaceIsUniformUnlikePlaneSlices) {
  const testing::AnalyticSurface surface = testing::extruded_sine();
  const MeshIndex mesh(surface.vertices, surface.faces);
  const UvMap map = build_uv_map(mesh, surface.type, surface.frame);
  const UvGrid grid(mesh, map, kCell, kCell);
  PatternOptions o;
  o.spacing = kSpacing;
  o.direction = 0.0;  // scan lines along u (= z): passes at constant arc length v across the wall
  const PatternResult r = plan(grid, o);
  ASSERT_TRUE(r.ok) << r.reason;

  std::map<int, std::pair<double, int>> x_of_pass;  // sum of x, count
  for (const Waypoint& w : r.waypoints)
    if (!w.connecting) x_of_pass[w.pass].first += w.point.x(), ++x_of_pass[w.pass].second;
  std::vector<double> xs;
  for (const auto& [pass, sum] : x_of_pass) xs.push_back(sum.first / sum.second);
  std::sort(xs.begin(), xs.end());
  const double z_mid = 0.25;
  std::vector<double> pattern_gaps, slice_gaps;
  for (std::size_t i = 1; i < xs.size(); ++i) pattern_gaps.push_back(section_length(mesh, z_mid, xs[i - 1], xs[i]));
  for (double x = xs.front(); x + kSpacing <= xs.back() + 1e-9; x += kSpacing)  // planes x = const, same spacing
    slice_gaps.push_back(section_length(mesh, z_mid, x, x + kSpacing));
  const SpacingStats p = stats(pattern_gaps), sl = stats(slice_gaps);
  std::cout << "surface spacing between neighbouring passes: uv raster mean " << p.mean << " m, CV " << p.cv
            << "; plane slices mean " << sl.mean << " m, CV " << sl.cv << "\n";
  RecordProperty("pattern_spacing_cv", std::to_string(p.cv));
  RecordProperty("plane_slice_spacing_cv", std::to_string(sl.cv));
  for (double g : pattern_gaps) EXPECT_NEAR(g, kSpacing, 0.03 * kSpacing);
  EXPECT_LT(p.cv, 0.01);
  EXPECT_GT(sl.cv, 3 * p.cv);  // the slices crowd where the wall is steep across x and thin out on the crests
}

TEST(PatternPlanner, SpiralFitsADiscAndNotARectangle) {
  // Squares of one cell: the boundary is a staircase no deeper than a cell.
  const Scene disc = flat_scene(0.4, 0.4, kCell, [](double x, double y) { return std::hypot(x - 0.2, y - 0.2) < 0.19; });
  PatternOptions o;
  o.spacing = kSpacing;
  for (PatternKind kind : {PatternKind::Spiral, PatternKind::DualSpiral}) {
    o.kind = kind;
    const PatternResult r = plan(*disc.grid, o);
    EXPECT_TRUE(r.ok) << to_string(kind) << ": " << r.reason;
    EXPECT_GT(r.passes, 4);
    EXPECT_EQ(r.uncovered, 0);
    expect_linked_neighbours(*disc.grid, all_neighbour_edges(*disc.grid), r.waypoints);
  }
  const Scene strip = flat_scene(0.45, 0.15, 0.05, [](double, double) { return true; });
  o.kind = PatternKind::Spiral;
  const PatternResult r = plan(*strip.grid, o);
  EXPECT_FALSE(r.ok);
  EXPECT_GT(r.breaks, 0);
  EXPECT_NE(r.reason.find("does not fit"), std::string::npos) << r.reason;
}

// Distance from p to the segment a-b.
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Cells of the grid farther than `radius` from the sprayed stretches of `waypoints`: consecutive on-pass
// waypoints of one pass, and past each end where the spray stops, a run-out along the chord over the
// pass's last three waypoints, as long as the end asks (Waypoint::run_out) or at least `run_out`.
std::vector<int> cells_beyond(const UvGrid& grid, const std::vector<Waypoint>& w, double radius, double run_out) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> sprayed;
  for (std::size_t s = 0; s < w.size();) {
    if (w[s].connecting) {
      ++s;
      continue;
    }
    std::size_t e = s;
    while (e + 1 < w.size() && !w[e + 1].connecting && w[e + 1].pass == w[s].pass) ++e;
    for (std::size_t i = s; i <= e; ++i) sprayed.emplace_back(w[i].uv, w[std::min(i + 1, e)].uv);
    const auto run = [&](std::size_t end, std::size_t inner) {
      const Eigen::Vector2d d = (w[end].uv - w[inner].uv).normalized();
      sprayed.emplace_back(w[end].uv, w[end].uv + std::max(run_out, w[end].run_out) * d);
    };
    if (e > s) {
      run(s, std::min(e, s + 2));
      run(e, e - std::min<std::size_t>(e - s, 2));
    }
    s = e + 1;
  }
  std::vector<int> out;
  for (int c = 0; c < grid.size(); ++c) {
    double nearest = INFINITY;
    for (const auto& [a, b] : sprayed) nearest = std::min(nearest, segment_distance(grid.cell(c).uv, a, b));
    if (nearest > radius + 1e-12) out.push_back(c);
  }
  return out;
}

TEST(PatternPlanner, ARaggedBoundaryIsCoveredByRunningPassesOnAlongTheirOwnLine) {
  // A plate of 1 cm squares, 24 rows of 0.30-0.39 m (for lines along u) or 40 columns of 0.20-0.29 m
  // (along v), each length a fixed pseudo-random draw: rows between two scan lines jut past both,
  // farther than the overshoot reaches.
  pattern_test::Draws draw{11};
  for (double deg : {0.0, 90.0}) {
    SCOPED_TRACE(std::to_string(deg) + " deg");
    std::vector<int> end(40);
    for (int& e : end) e = (deg == 0.0 ? 30 : 20) + draw(10);
    const Scene s = flat_scene(deg == 0.0 ? 0.5 : 0.4, deg == 0.0 ? 0.24 : 0.34, kCell, [&](double x, double y) {
      const int i = static_cast<int>(x / kCell), j = static_cast<int>(y / kCell);
      return deg == 0.0 ? i <= end[j] : j <= end[i];
    });
    PatternOptions o;
    o.spacing = kSpacing;
    o.direction = deg * kDeg;
    o.run_out = 0.03;
    const PatternResult r = plan(*s.grid, o);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_NEAR(r.direction, deg * kDeg, 1e-12) << r.note;
    // The overshoot alone leaves cells of the juts uncovered; the lengthened run-outs cover every cell.
    std::vector<Waypoint> without = r.waypoints;
    for (Waypoint& w : without) w.run_out = 0.0;
    EXPECT_FALSE(cells_beyond(*s.grid, without, r.coverage_radius, o.run_out).empty());
    EXPECT_TRUE(r.uncovered_cells.empty());
    EXPECT_TRUE(cells_beyond(*s.grid, r.waypoints, r.coverage_radius, o.run_out).empty());
    EXPECT_GT(r.extended_ends, 0);
    EXPECT_NE(r.note.find("run out farther than the overshoot"), std::string::npos) << r.note;
    const Eigen::Vector2d along(std::cos(deg * kDeg), std::sin(deg * kDeg));
    for (const Waypoint& w : r.waypoints) {
      EXPECT_LE(w.run_out, o.run_out + 2 * o.spacing + 1e-12);
      if (w.run_out == 0.0) {
        EXPECT_EQ(w.line_chord_uv.norm(), 0.0);
        continue;
      }
      // Each end carries its pass's own line for Stage D to run out along: the scan line, in 3D the same
      // chord (uv = (x, y) on this plate).
      EXPECT_NEAR(std::abs(w.line_chord_uv.normalized().dot(along)), 1.0, 1e-12);
      EXPECT_LT((w.line_chord - Eigen::Vector3d(w.line_chord_uv.x(), w.line_chord_uv.y(), 0.0)).norm(), 1e-12);
    }
  }
}

// A pass end that sprays all of its run-out leaves Waypoint::spray_out infinite: Stage D runs it out by the
// overshoot in m, which on a curved part may reach a hair past run_out's length in uv, and the spray must stay
// on to the tip (a finite spray_out turned it off a hair before it: a step of no length the timer stalled on).
TEST(PatternPlanner, APassEndThatSpraysItsWholeRunOutSpraysToItsTip) {
  const Scene s = flat_scene(0.3, 0.2, kCell, [](double, double) { return true; });
  PatternOptions o;
  o.spacing = kSpacing;
  o.run_out = 0.03;
  const PatternResult r = plan(*s.grid, o);
  ASSERT_TRUE(r.ok) << r.reason;
  int ends = 0;
  for (const Waypoint& w : r.waypoints) {
    if (w.run_out == 0.0) continue;
    ++ends;
    EXPECT_TRUE(std::isinf(w.spray_out)) << w.spray_out;
  }
  EXPECT_GE(ends, 2);
}

TEST(PatternPlanner, RejectsBadInput) {
  const Scene s = flat_scene(0.1, 0.1, 0.05, [](double, double) { return true; });
  PatternOptions o;
  o.spacing = 0.5 * kCell;
  EXPECT_THROW(PatternPlanner(*s.grid, {}, o), InvalidInputError);
  o.spacing = kSpacing;
  o.direction_step = 0.0;
  EXPECT_THROW(PatternPlanner(*s.grid, {}, o), InvalidInputError);
  o.direction_step = 5 * kDeg;
  EXPECT_THROW(PatternPlanner(*s.grid, {{0, s.grid->size()}}, o).plan(), InvalidInputError);
  EXPECT_THROW(pattern_kind_from_string("zigzag"), InvalidInputError);
  EXPECT_EQ(pattern_kind_from_string("dual_spiral"), PatternKind::DualSpiral);
}

}  // namespace
}  // namespace freecover
