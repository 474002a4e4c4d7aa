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

/// A surface, its triangulation and the noise up to which all of the targets are asserted;
/// above it only the presence of the clean cells is (the rest is measured and printed, see the
/// comment at INSTANTIATE below).
struct Case {
  const char* name;
  AnalyticSurface (*make)(double jitter);
  double jitter;          ///< cells: 0 regular, 0.3 irregular
  double asserted_up_to;  ///< sigma, m
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }  // gtest names the failing case

AnalyticSurface make_sine(double jitter) { return testing::extruded_sine(300, 180, 11, jitter); }       // 108k faces, 2.7 mm edges
AnalyticSurface make_bell(double jitter) { return testing::bell(testing::kPi, 200, 180, 12, jitter); }  // 72k faces, 2.5 mm edges
AnalyticSurface make_round_bell(double jitter) {  // closed around the axis: u's seam at phi = 0
  return testing::bell(2 * testing::kPi, 400, 180, 15, jitter);                                         // 144k faces, 2.5 mm edges
}
AnalyticSurface make_l_wall(double jitter) { return testing::l_wall(400, 150, 13, jitter); }            // 120k faces, 2.6 mm edges
AnalyticSurface make_corner(double jitter) { return testing::extruded_corner(240, 120, 14, jitter); }   // 58k faces, 2.5 mm edges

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
                                     std::pair{0.5e-3, 7u}}) {
    const AnalyticSurface noisy = testing::with_normal_noise(clean, sigma, seed);
    const MeshIndex mesh(noisy.vertices, noisy.faces);
    const UvMap map = build_uv_map(mesh, noisy.type, noisy.frame);
    const UvGrid grid(mesh, map, kCell, kCell);
    const std::string what = noisy.name + " sigma " + std::to_string(1e3 * sigma) + " mm, seed " + std::to_string(seed);
    const bool asserted = sigma <= GetParam().asserted_up_to + 1e-12;
    for (const auto& w : map.warnings)
      if (asserted && std::find(clean_kinds.begin(), clean_kinds.end(), kind(w)) == clean_kinds.end())
        ADD_FAILURE() << what << ": uv warning from the noise: " << w;

    // Every clean cell centre should lie in the noisy uv domain, on the same point of the part: the
    // distance is split into its part along the clean normal (the noise itself) and the part along
    // the surface (what the uv map got wrong).
    int present = 0, off = 0;
    double worst_along = 0.0, worst_normal = 0.0, worst_du = 0.0, worst_dv = 0.0;
    for (const UvCell& c : clean_grid.cells()) {
      const auto p = grid.surface_at(c.uv);
      if (!p) continue;
      ++present;
      const Eigen::Vector3d d = p->point - c.point;
      const double along = (d - d.dot(c.normal) * c.normal).norm();
      worst_along = std::max(worst_along, along);
      off += along > 1e-3;
      const Eigen::Vector3d tu =
          (clean.point_at(c.uv.x() + 1e-4, c.uv.y()) - clean.point_at(c.uv.x() - 1e-4, c.uv.y())).normalized();
      const Eigen::Vector3d tv =
          (clean.point_at(c.uv.x(), c.uv.y() + 1e-4) - clean.point_at(c.uv.x(), c.uv.y() - 1e-4)).normalized();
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
    EXPECT_GE(fraction, 0.99) << what;  // holds on every surface, at every sigma
    if (!asserted) continue;
    EXPECT_NEAR(double(grid.size()) / clean_grid.size(), 1.0, 0.01) << what;
    EXPECT_LT(cv_u, 0.03) << what;
    EXPECT_LT(cv_v, 0.03) << what;
    EXPECT_LT(worst_along, 1e-3) << what;
    EXPECT_LT(worst_normal, 5.0 * testing::kPi / 180) << what;
  }
}

// Not yet reached (issue 15, measured by this test and printed), 2026-12-20:
// - The sharp 90 deg edge at 0.5 mm: cell centres up to 0.8-1.0 mm off along v beyond the edge, cell
//   normals up to 4.5-6.8 deg off the clean ones (cells astride the edge). The smoothing no longer
//   rounds the edge (each side is smoothed alone, see kCreaseSideCos in smoothing.cpp); what is left
//   is the noise of the vertices on the edge itself (a vertex moved by d along the bisector shortens
//   the section through it by about 1.4 d): they are smoothed with each other only, along the edge.
// There only the presence of the clean cells is asserted. The SoR and SoTR cases are asserted up to
// 0.5 mm since u takes the offset of the vertex's level, not its own (level_offsets in uv_map.cpp),
// and a SoTR's u starts on C_0 itself: before, the bell was 1.3-1.5 mm off along u at 0.5 mm (spacing
// CV 3.6 %) and the L wall 1.8 and 2.6 mm at 0.3 and 0.5 mm. The edge was 1.1-2.0 mm off at 0.1-0.5
// mm before the smoothing kept its sides apart.
INSTANTIATE_TEST_SUITE_P(
    Surfaces, NoisyGrid,
    ::testing::Values(Case{"sine_irregular", make_sine, 0.3, 0.5e-3}, Case{"sine_regular", make_sine, 0.0, 0.5e-3},
                      Case{"bell_irregular", make_bell, 0.3, 0.5e-3}, Case{"bell_regular", make_bell, 0.0, 0.5e-3},
                      Case{"round_bell_irregular", make_round_bell, 0.3, 0.5e-3},
                      Case{"l_wall_irregular", make_l_wall, 0.3, 0.5e-3},
                      Case{"l_wall_regular", make_l_wall, 0.0, 0.5e-3},
                      Case{"corner_irregular", make_corner, 0.3, 0.3e-3},
                      Case{"corner_regular", make_corner, 0.0, 0.3e-3}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace freecover
