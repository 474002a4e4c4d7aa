// The uv map and grid on scan-like meshes (issue 15): the analytic surfaces at about 2.5 mm edges,
// regular and irregular triangulations, with Gaussian noise of 0.1, 0.3 and 0.5 mm along the normals
// (the test makes the meshes). The grid must match the clean mesh's: >= 99 % of the clean cells
// present, neighbour spacing CV < 3 %, cell centres within 1 mm of the clean ones along the surface
// (the noise itself moves them along the normal: no uv map can take that away), no uv warning
// raised by the noise alone, and cell normals within 5 deg of the clean ones.
#include "surface/analytic_surfaces.hpp"

#include <freecover/surface/uv_grid.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace freecover {
namespace {

using testing::AnalyticSurface;

constexpr double kCell = 0.01;  // the job's default cell, m

/// A surface, its triangulation and where its noise runs.
struct Case {
  const char* name;
  AnalyticSurface (*make)(double jitter);
  double jitter;              ///< cells: 0 regular, 0.3 irregular
  bool mesh_normals = false;  ///< noise along the mesh's vertex normals (with_mesh_normal_noise), not the true ones
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }  // gtest names the failing case

AnalyticSurface make_sine(double jitter) { return testing::extruded_sine(300, 180, 11, jitter); }       // 108k faces, 2.7 mm edges
AnalyticSurface make_bell(double jitter) { return testing::bell(testing::kPi, 200, 180, 12, jitter); }  // 72k faces, 2.5 mm edges
AnalyticSurface make_round_bell(double jitter) {  // closed around the axis: u's seam at phi = 0
  return testing::bell(2 * testing::kPi, 400, 180, 15, jitter);                                         // 144k faces, 2.5 mm edges
}
AnalyticSurface make_oblique_bell(double jitter) {  // v = 0 is no level circle (see oblique_bell)
  return testing::oblique_bell(200, 180, 16, jitter);                                                   // 72k faces, 2.5 mm edges
}
AnalyticSurface make_l_wall(double jitter) { return testing::l_wall(400, 150, 13, jitter); }            // 120k faces, 2.6 mm edges
AnalyticSurface make_corner(double jitter) { return testing::extruded_corner(240, 120, 14, jitter); }   // 58k faces, 2.5 mm edges
// The L wall leaning at its foot (as a cove does, tests/corpus/shapes.py), where U's plane meets it: the
// noise takes the foot off that plane (see kSectionSigmas in uv_map.cpp).
AnalyticSurface make_leaning_l_wall(double jitter) { return testing::l_wall(400, 150, 17, jitter, 0.4); }  // 120k faces, 2.6 mm edges

/// Coefficient of variation of the samples, e.g. 0.01 for 1 %.
double cv(const std::vector<double>& x) {
  double sum = 0.0, sum2 = 0.0;
  for (double r : x) {
    sum += r;
    sum2 += r * r;
  }
  const double mean = sum / x.size();
  return std::sqrt(std::max(0.0, sum2 / x.size() - mean * mean)) / mean;
}

/// Neighbour distances along u and along v over their analytic values (the sheared v step of a SoR
/// with a sloping profile included, see uv_grid_test.cpp).
std::pair<double, double> spacing_cv(const UvGrid& grid, const AnalyticSurface& s) {
  std::vector<double> along_u, along_v;
  for (const UvCell& c : grid.cells()) {
    const Eigen::Vector3d here = s.point_at(c.uv.x(), c.uv.y());
    if (const int right = grid.index(c.j + 1, c.k); right >= 0)
      along_u.push_back((grid.cell(right).point - c.point).norm() /
                        (s.point_at(c.uv.x() + grid.du(), c.uv.y()) - here).norm());
    if (const int up = grid.index(c.j, c.k + 1); up >= 0)
      along_v.push_back((grid.cell(up).point - c.point).norm() /
                        (s.point_at(c.uv.x(), c.uv.y() + grid.dv()) - here).norm());
  }
  return {cv(along_u), cv(along_v)};
}

/// What a warning says without its figures ("# unmapped, # folded, ..."): two maps raise the same
/// kind of warning when these agree.
std::string kind(const std::string& warning) {
  std::string out;
  for (char c : warning.substr(0, warning.find('(')))
    if (!std::isdigit(static_cast<unsigned char>(c)) && c != '.') out += c;
  return out;
}

class NoisyGrid : public ::testing::TestWithParam<Case> {};

TEST_P(NoisyGrid, MatchesTheCleanGrid) {
  const AnalyticSurface clean = GetParam().make(GetParam().jitter);
  const MeshIndex clean_mesh(clean.vertices, clean.faces);
  const UvMap clean_map = build_uv_map(clean_mesh, clean.type, clean.frame);
  const UvGrid clean_grid(clean_mesh, clean_map, kCell, kCell);
  const auto [clean_cv_u, clean_cv_v] = spacing_cv(clean_grid, clean);
  std::cout << "  " << clean.name << " (jitter " << GetParam().jitter << "): " << clean.faces.rows() << " faces, "
            << clean_grid.size() << " cells, spacing CV u " << 100 * clean_cv_u << "%, v " << 100 * clean_cv_v
            << "%\n";
  std::vector<std::string> clean_kinds;
  for (const auto& w : clean_map.warnings) clean_kinds.push_back(kind(w));

  for (const auto& [sigma, seed] : {std::pair{0.1e-3, 100u}, std::pair{0.3e-3, 100u}, std::pair{0.5e-3, 100u},
                                     std::pair{0.5e-3, 7u}, std::pair{0.5e-3, 31u}}) {
    const AnalyticSurface noisy = GetParam().mesh_normals ? testing::with_mesh_normal_noise(clean, sigma, seed)
                                                          : testing::with_normal_noise(clean, sigma, seed);
    const MeshIndex mesh(noisy.vertices, noisy.faces);
    const UvMap map = build_uv_map(mesh, noisy.type, noisy.frame);
    const UvGrid grid(mesh, map, kCell, kCell);
    const std::string what = noisy.name + " sigma " + std::to_string(1e3 * sigma) + " mm, seed " + std::to_string(seed);
    for (const auto& w : map.warnings)
      if (std::find(clean_kinds.begin(), clean_kinds.end(), kind(w)) == clean_kinds.end())
        ADD_FAILURE() << what << ": uv warning from the noise: " << w;

    // Every clean cell centre should lie in the noisy uv domain, on the same point of the part: the
    // distance is split into its part along the surface's normal there (the noise itself) and the part
    // along the surface (what the uv map got wrong). The analytic normal, not the cell's: next to a
    // sharp edge the cell normal, averaged over a disc, leans toward the other side, and would count
    // some of the noise as a shift along the surface.
    int present = 0, off = 0;
    double worst_along = 0.0, worst_normal = 0.0, worst_du = 0.0, worst_dv = 0.0;
    for (const UvCell& c : clean_grid.cells()) {
      const auto p = grid.surface_at(c.uv);
      if (!p) continue;
      ++present;
      const Eigen::Vector3d d = p->point - c.point;
      const Eigen::Vector3d tu =
          (clean.point_at(c.uv.x() + 1e-4, c.uv.y()) - clean.point_at(c.uv.x() - 1e-4, c.uv.y())).normalized();
      const Eigen::Vector3d tv =
          (clean.point_at(c.uv.x(), c.uv.y() + 1e-4) - clean.point_at(c.uv.x(), c.uv.y() - 1e-4)).normalized();
      const Eigen::Vector3d normal = tu.cross(tv).normalized();
      const double along = (d - d.dot(normal) * normal).norm();
      worst_along = std::max(worst_along, along);
      off += along > 1e-3;
      worst_du = std::max(worst_du, std::abs(d.dot(tu)));
      worst_dv = std::max(worst_dv, std::abs(d.dot(tv)));
      if (const int i = grid.cell_at(c.uv); i >= 0)
        worst_normal = std::max(worst_normal, std::acos(std::min(1.0, grid.cell(i).normal.dot(c.normal))));
    }
    const double fraction = double(present) / clean_grid.size();
    const auto [cv_u, cv_v] = spacing_cv(grid, clean);
    std::cout << "    sigma " << 1e3 * sigma << " mm (seed " << seed << "): " << grid.size() << " cells, " << 100 * fraction
              << "% of the clean cells present, spacing CV u " << 100 * cv_u << "%, v " << 100 * cv_v
              << "%, centres off by up to " << 1e3 * worst_along << " mm along the surface (" << off
              << " cells > 1 mm; up to " << 1e3 * worst_du << " mm along u, " << 1e3 * worst_dv
              << " mm along v); normals within " << worst_normal * 180 / testing::kPi << " deg\n";
    EXPECT_GE(fraction, 0.99) << what;
    EXPECT_NEAR(double(grid.size()) / clean_grid.size(), 1.0, 0.01) << what;
    EXPECT_LT(cv_u, 0.03) << what;
    EXPECT_LT(cv_v, 0.03) << what;
    EXPECT_LT(worst_along, 1e-3) << what;
    EXPECT_LT(worst_normal, 5.0 * testing::kPi / 180) << what;
  }
}

// Every criterion holds on every case up to 0.5 mm (issue 15), 2026-12-21. What each took:
// - A wall leaning at its foot, noise along the mesh's vertex normals: C_0 and U taken with a tolerance
//   of the noise (kSectionSigmas in uv_map.cpp); before, U came out in pieces and 62-70 % of the clean
//   cells were present, centres up to 0.5 m off, at 0.1-0.5 mm.
// - SoR and SoTR: u takes the offset of the vertex's level, not its own (level_offsets in uv_map.cpp),
//   and a SoTR's u starts on C_0 itself: before, the bell was 1.3-1.5 mm off along u at 0.5 mm (spacing
//   CV 3.6 %) and the L wall 1.8 and 2.6 mm at 0.3 and 0.5 mm. A level is the vertices near the same
//   point of the profile, not of the same v: on the obliquely cut bell that was 4.5-4.7 mm along u at
//   0.1-0.5 mm.
// - The sharp 90 deg edge: each side smoothed alone (kCreaseSideCos in smoothing.cpp; 1.1-2.0 mm off
//   at 0.1-0.5 mm before), the crease vertices moved onto the line where the sides meet (settle_creases;
//   0.78-1.00 mm off at 0.5 mm before), and cell normals over a disc of 1.5 cells (kNormalDiscCells in
//   uv_grid.cpp; 4.2-6.0 deg off next to the edge with one cell).
INSTANTIATE_TEST_SUITE_P(
    Surfaces, NoisyGrid,
    ::testing::Values(Case{"sine_irregular", make_sine, 0.3}, Case{"sine_regular", make_sine, 0.0},
                      Case{"bell_irregular", make_bell, 0.3}, Case{"bell_regular", make_bell, 0.0},
                      Case{"round_bell_irregular", make_round_bell, 0.3},
                      Case{"oblique_bell_irregular", make_oblique_bell, 0.3},
                      Case{"oblique_bell_regular", make_oblique_bell, 0.0},
                      Case{"l_wall_irregular", make_l_wall, 0.3},
                      Case{"l_wall_regular", make_l_wall, 0.0},
                      Case{"corner_irregular", make_corner, 0.3},
                      Case{"corner_regular", make_corner, 0.0},
                      Case{"leaning_l_wall_irregular_mesh_normals", make_leaning_l_wall, 0.3, true}),
    [](const auto& info) { return std::string(info.param.name); });

// The leaning L wall on 16 mm edges, coarser than the cell, as the corpus's meshes (cove_corner-irr-noise-
// upright), with 0.1 mm of noise along the mesh's vertex normals. Such a mesh is measured as it is (no
// smoothing, smoothing.hpp), so its noise goes into the normals and u unfiltered, and NoisyGrid's centres
// and normals do not hold (0.3 mm: up to 1.7 mm along u, normals 6 deg off). Asserted: C_0 stays whole
// and the grid keeps the clean one's cells. Before kSectionSigmas (uv_map.cpp) the corpus case's U came
// out in pieces (139 of 226 cells); before U's direction was taken over a chord (guide_in_frame), seed 7
// reversed u (no clean cell present). Open: at 0.3 mm, seed 7, the sections start 5 cm up the start edge
// (2.8 % more cells); at 0.5 mm the domain has 113 % of the area.
TEST(CoarseNoisyGrid, KeepsTheCleanCells) {
  const AnalyticSurface clean = testing::l_wall(64, 26, 18, 0.3, 0.4);  // 3.3k faces
  const MeshIndex clean_mesh(clean.vertices, clean.faces);
  const UvMap clean_map = build_uv_map(clean_mesh, clean.type, clean.frame);
  const UvGrid clean_grid(clean_mesh, clean_map, kCell, kCell);
  std::vector<std::string> clean_kinds;
  for (const auto& w : clean_map.warnings) clean_kinds.push_back(kind(w));
  for (const unsigned seed : {100u, 7u, 31u}) {
    const AnalyticSurface noisy = testing::with_mesh_normal_noise(clean, 0.1e-3, seed);
    const MeshIndex mesh(noisy.vertices, noisy.faces);
    const UvMap map = build_uv_map(mesh, noisy.type, noisy.frame);
    const UvGrid grid(mesh, map, kCell, kCell);
    const std::string what = "seed " + std::to_string(seed);
    for (const auto& w : map.warnings)
      if (std::find(clean_kinds.begin(), clean_kinds.end(), kind(w)) == clean_kinds.end())
        ADD_FAILURE() << what << ": uv warning from the noise: " << w;
    EXPECT_NEAR(map.c0.length(), clean_map.c0.length(), 1e-3) << what;
    int present = 0;
    for (const UvCell& c : clean_grid.cells()) present += grid.surface_at(c.uv).has_value();
    EXPECT_GE(double(present) / clean_grid.size(), 0.99) << what;
    EXPECT_NEAR(double(grid.size()) / clean_grid.size(), 1.0, 0.01) << what;
  }
}

}  // namespace
}  // namespace freecover
