#include "surface/analytic_surfaces.hpp"

#include <freecover/error.hpp>
#include <freecover/surface/uv_grid.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace freecover {
namespace {

using testing::AnalyticSurface;

/// Relative deviation statistics of neighbour distances from their expected value.
struct Spread {
  double worst = 0.0, mean = 0.0, cv = 0.0;
  int count = 0;
};

Spread spread(const std::vector<double>& ratio) {
  Spread s;
  s.count = static_cast<int>(ratio.size());
  if (ratio.empty()) return s;
  double sum = 0.0, sum2 = 0.0;
  for (double r : ratio) {
    s.worst = std::max(s.worst, std::abs(r - 1.0));
    sum += r;
    sum2 += r * r;
  }
  s.mean = sum / ratio.size();
  s.cv = std::sqrt(std::max(0.0, sum2 / ratio.size() - s.mean * s.mean)) / s.mean;
  return s;
}

struct Case {
  const char* name;
  AnalyticSurface (*make)();
};

AnalyticSurface make_sine() { return testing::extruded_sine(120, 50); }
AnalyticSurface make_cylinder() { return testing::cylinder(testing::kPi, 96, 40); }
AnalyticSurface make_cone() { return testing::cone(testing::kPi / 2, 60, 40); }
AnalyticSurface make_bell() { return testing::bell(testing::kPi / 2, 60, 60); }
AnalyticSurface make_l_wall() { return testing::l_wall(150, 30); }

class AnalyticGrid : public ::testing::TestWithParam<Case> {};

// Neighbouring cell centres lie du apart along u and dv apart along v, measured in 3D (chords).
// "Expected" is the distance between the analytic points at the two cell centres: du and dv on a
// SoT, a cylinder and the straight part of a SoTR; on a SoR with a sloping profile the v step is
// sheared by u = r phi (see uv_map.cpp), and so is a SoTR past a corner when its profile leans; there
// it is compared with the analytic sheared distance and the plain dv ratio is only reported.
TEST_P(AnalyticGrid, CellsAreEvenlySpacedAndCoverTheSurface) {
  const AnalyticSurface s = GetParam().make();
  const MeshIndex mesh(s.vertices, s.faces);
  const UvMap map = build_uv_map(mesh, s.type, s.frame);
  const double du = 0.02, dv = 0.02;
  const UvGrid grid(mesh, map, du, dv);
  ASSERT_GT(grid.size(), 100);

  double worst_point = 0.0;
  std::vector<double> along_u, along_v, along_v_plain;
  for (int i = 0; i < grid.size(); ++i) {
    const UvCell& c = grid.cell(i);
    worst_point = std::max(worst_point, (c.point - s.point_at(c.uv.x(), c.uv.y())).norm());
    EXPECT_NEAR(c.normal.norm(), 1.0, 1e-12);
    const int right = grid.index(c.j + 1, c.k);
    if (right >= 0) {
      along_u.push_back((grid.cell(right).point - c.point).norm() / du);
    }
    const int up = grid.index(c.j, c.k + 1);
    if (up >= 0) {
      const double d = (grid.cell(up).point - c.point).norm();
      const double expected = (s.point_at(c.uv.x(), c.uv.y() + dv) - s.point_at(c.uv.x(), c.uv.y())).norm();
      along_v.push_back(d / expected);
      along_v_plain.push_back(d / dv);
    }
  }
  const Spread u = spread(along_u), v = spread(along_v), vp = spread(along_v_plain);
  std::cout << "  " << s.name << ": " << grid.size() << " cells; along u: worst " << 100 * u.worst << "%, CV "
            << 100 * u.cv << "%; along v vs analytic: worst " << 100 * v.worst << "%, CV " << 100 * v.cv
            << "%; along v vs dv: worst " << 100 * vp.worst << "%, CV " << 100 * vp.cv << "%; centre error "
            << 1e3 * worst_point << " mm\n";
  EXPECT_LT(worst_point, 1e-3);
  // Chords of a curved surface are shorter than du by at most du^2 kappa^2 / 24 (< 0.1% here).
  EXPECT_LT(u.worst, 0.02);
  EXPECT_LT(v.worst, 0.02);
  if (s.name == "extruded_sine" || s.name == "cylinder") EXPECT_LT(vp.worst, 0.02);

  // Coverage: du dv per cell against the mesh area. Cells whose centre falls inside cover the domain up
  // to half a cell along its boundary, so the tolerance is 5% for cells this small relative to the part.
  const double cell_area = grid.size() * du * dv;
  EXPECT_NEAR(cell_area / mesh.area(), 1.0, 0.05) << s.name;
}

INSTANTIATE_TEST_SUITE_P(Surfaces, AnalyticGrid,
                         ::testing::Values(Case{"sine", make_sine}, Case{"cylinder", make_cylinder},
                                           Case{"cone", make_cone}, Case{"bell", make_bell},
                                           Case{"l_wall", make_l_wall}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(UvGrid, LookupsAreConsistentBothWays) {
  const AnalyticSurface s = testing::bell();
  const MeshIndex mesh(s.vertices, s.faces);
  const UvGrid grid(mesh, build_uv_map(mesh, s.type, s.frame), 0.03, 0.02);
  for (int i = 0; i < grid.size(); i += 7) {
    const UvCell& c = grid.cell(i);
    EXPECT_EQ(grid.cell_at(c.uv), i);
    EXPECT_EQ(grid.index(c.j, c.k), i);
    const auto p = grid.surface_at(c.uv);
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->face, c.face);
    EXPECT_LT((p->point - c.point).norm(), 1e-12);
    EXPECT_LT((grid.uv_of(p->face, p->barycentric) - c.uv).norm(), 1e-9);
    EXPECT_NEAR(c.uv.x(), grid.uv_min().x() + (c.j + 0.5) * grid.du(), 1e-12);
  }
  EXPECT_FALSE(grid.surface_at(Eigen::Vector2d(-1.0, -1.0)).has_value());
  EXPECT_EQ(grid.cell_at(Eigen::Vector2d(-1.0, 0.1)), -1);
  EXPECT_THROW(grid.uv_of(mesh.num_faces(), Eigen::Vector3d(1, 0, 0)), InvalidInputError);
  EXPECT_THROW(UvGrid(mesh, build_uv_map(mesh, s.type, s.frame), 0.0, 0.01), InvalidInputError);
}

TEST(UvGrid, NormalsFaceTheToolSideAndFlip) {
  const AnalyticSurface s = testing::cylinder();
  const MeshIndex mesh(s.vertices, s.faces);
  const UvMap map = build_uv_map(mesh, s.type, s.frame);
  const UvGrid out(mesh, map, 0.02, 0.02, +1), in(mesh, map, 0.02, 0.02, -1);
  ASSERT_EQ(out.size(), in.size());
  for (int i = 0; i < out.size(); ++i) {
    const Eigen::Vector3d radial(out.cell(i).point.x(), out.cell(i).point.y(), 0.0);
    const double outward = out.cell(i).normal.dot(radial.normalized());
    EXPECT_GT(std::abs(outward), 0.99);
    EXPECT_NEAR(in.cell(i).normal.dot(radial.normalized()), -outward, 1e-12);
  }
}

TEST(UvGrid, NeighboursAndBoundaryOfARectangle) {
  const AnalyticSurface s = testing::cylinder(testing::kPi, 48, 20);  // uv domain [0, 0.2 pi] x [0, 0.4]
  const MeshIndex mesh(s.vertices, s.faces);
  const UvGrid grid(mesh, build_uv_map(mesh, s.type, s.frame), 0.05, 0.05);
  EXPECT_EQ(grid.num_u(), static_cast<int>(std::ceil(0.2 * testing::kPi / 0.05)));
  int rows_with_cells = 0;  // num_v may hold one more, empty row when rounding puts v_max a hair above 0.4
  for (int k = 0; k < grid.num_v(); ++k) rows_with_cells += grid.index(0, k) >= 0;
  EXPECT_EQ(rows_with_cells, 8);
  const int corner = grid.index(0, 0), middle = grid.index(3, 3);
  ASSERT_GE(corner, 0);
  ASSERT_GE(middle, 0);
  EXPECT_EQ(grid.neighbours(corner).size(), 2u);
  EXPECT_EQ(grid.neighbours(corner, true).size(), 3u);
  EXPECT_EQ(grid.neighbours(middle).size(), 4u);
  EXPECT_EQ(grid.neighbours(middle, true).size(), 8u);
  ASSERT_EQ(grid.boundary().size(), 1u);
  double area = 0.0;
  const auto& loop = grid.boundary().front();
  for (std::size_t i = 0; i < loop.size(); ++i)
    area += 0.5 * (loop[i].x() * loop[(i + 1) % loop.size()].y() - loop[(i + 1) % loop.size()].x() * loop[i].y());
  EXPECT_NEAR(area, 0.2 * testing::kPi * 0.4, 1e-3);  // counter-clockwise, the domain's area
}

double signed_area(const std::vector<Eigen::Vector2d>& loop) {
  double area = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i)
    area += 0.5 * (loop[i].x() * loop[(i + 1) % loop.size()].y() - loop[(i + 1) % loop.size()].x() * loop[i].y());
  return area;
}

TEST(UvGrid, BoundaryOfAPlateWithAHoleListsTheHoleClockwise) {
  const AnalyticSurface s = testing::plate_with_hole();
  const MeshIndex mesh(s.vertices, s.faces);
  const UvMap map = build_uv_map(mesh, s.type, s.frame);
  for (Eigen::Index v = 0; v < s.vertices.rows(); ++v) EXPECT_LT((map.vertex_uv.row(v) - s.uv.row(v)).norm(), 1e-12);
  const UvGrid grid(mesh, map, 0.01, 0.01);
  EXPECT_EQ(grid.size(), 30 * 40 - 10 * 5);  // 1 cm cells on the 0.3 x 0.4 m plate, less the 0.05 x 0.1 m hole
  ASSERT_EQ(grid.boundary().size(), 2u);
  EXPECT_NEAR(signed_area(grid.boundary()[0]), 0.3 * 0.4, 1e-12);    // the outline, counter-clockwise
  EXPECT_NEAR(signed_area(grid.boundary()[1]), -0.05 * 0.1, 1e-12);  // the hole, clockwise
  EXPECT_EQ(grid.boundary()[0].size(), 28u);  // every grid vertex on the outline: 2 (8 + 6)
  EXPECT_EQ(grid.boundary()[1].size(), 6u);
}

TEST(UvGrid, FullRevolutionWrapsAcrossTheSeam) {
  const AnalyticSurface s = testing::cylinder(2 * testing::kPi, 64, 20);
  const MeshIndex mesh(s.vertices, s.faces);
  const UvGrid grid(mesh, build_uv_map(mesh, s.type, s.frame), 0.02, 0.02);
  EXPECT_NEAR(grid.size() * 0.02 * 0.02 / mesh.area(), 1.0, 0.05);
  int wrapped_rows = 0;
  for (int k = 0; k < grid.num_v(); ++k) {
    int first = -1, last = -1;  // the seam is jagged (the phi = 0 column is jittered too): skip rows it cuts
    for (int j = 0; j < grid.num_u() && first < 0; ++j) first = grid.index(j, k);
    for (int j = grid.num_u() - 1; j >= 0 && last < 0; --j) last = grid.index(j, k);
    if (first < 0) continue;
    const auto n = grid.neighbours(first);
    if (std::find(n.begin(), n.end(), last) == n.end()) continue;
    ++wrapped_rows;
    // Across the seam the step is at most two cells (the circle is rarely a whole number of cells).
    EXPECT_LE((grid.cell(first).point - grid.cell(last).point).norm(), 2 * 0.02 + 1e-9);
  }
  EXPECT_GE(wrapped_rows, grid.num_v() / 2);
}

// A partial SoR whose edge lies behind C_0 (phi < 0), from a noise's width to more than a quarter
// turn: u stays one interval (the cut falls in the part's open side), every row is one run of cells,
// and no cell neighbours one across the seam.
TEST(UvGrid, PartialRevolutionAcrossPhiZeroStaysOneInterval) {
  for (const double sigma : {0.0, 0.3e-3})
    for (const double behind : {0.0, 0.003, 0.4, testing::kPi / 2}) {
      AnalyticSurface s = testing::bell(testing::kPi, 60, 40);
      if (sigma > 0.0) s = testing::with_normal_noise(s, sigma, 11);
      const Eigen::Matrix3d turn = Eigen::AngleAxisd(-behind, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (Eigen::Index v = 0; v < s.vertices.rows(); ++v)  // the part turns, S_f stays
        s.vertices.row(v) = (turn * Eigen::Vector3d(s.vertices.row(v))).transpose();
      const MeshIndex mesh(s.vertices, s.faces);
      const double cell = 0.02;
      const UvGrid grid(mesh, build_uv_map(mesh, s.type, s.frame), cell, cell);
      SCOPED_TRACE("sigma " + std::to_string(sigma) + " m, edge " + std::to_string(behind) + " rad behind C_0");
      EXPECT_LE(grid.num_u() * cell, testing::kPi * 0.2 + 2 * cell);  // half a turn at the widest radius
      for (int k = 0; k < grid.num_v(); ++k) {
        int first = grid.num_u(), last = -1, count = 0;
        for (int j = 0; j < grid.num_u(); ++j)
          if (grid.index(j, k) >= 0) {
            first = std::min(first, j);
            last = j;
            ++count;
          }
        if (count > 0) EXPECT_EQ(count, last - first + 1) << "row " << k << " has a gap";
      }
      for (int i = 0; i < grid.size(); ++i)
        for (const int n : grid.neighbours(i, true))
          EXPECT_LE(std::abs(grid.cell(n).j - grid.cell(i).j), 1) << "cell " << i << " neighbours " << n;
    }
}

TEST(UvGrid, CopiesOutliveTheMeshAndTheMap) {
  const AnalyticSurface s = testing::extruded_sine();
  std::optional<UvGrid> copy;
  {
    const MeshIndex mesh(s.vertices, s.faces);
    const UvMap map = build_uv_map(mesh, s.type, s.frame);
    const UvGrid grid(mesh, map, 0.02, 0.02);
    copy = grid;
  }
  ASSERT_GT(copy->size(), 0);
  EXPECT_TRUE(copy->surface_at(copy->cell(0).uv).has_value());
  EXPECT_EQ(copy->uv_map().type, SurfaceType::SoT);
}

}  // namespace
}  // namespace freecover
