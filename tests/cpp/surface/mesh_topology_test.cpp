#include "surface/mesh_topology.hpp"

#include "surface/analytic_surfaces.hpp"

#include <gtest/gtest.h>

namespace freecover::surface_detail {
namespace {

Vertices tetrahedron_vertices() {
  Vertices v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  return v;
}

TEST(MeshTopology, ClosedSurfaceHasNoBoundary) {
  Faces f(4, 3);
  f << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  const MeshTopology topology(tetrahedron_vertices(), f);
  for (int v = 0; v < 4; ++v) EXPECT_FALSE(topology.on_boundary(v)) << v;
}

TEST(MeshTopology, OpenFanHasItsRimOnTheBoundary) {
  Faces f(3, 3);  // the tetrahedron without its base 0-2-1: vertex 3 is the apex of an open fan
  f << 0, 1, 3, 1, 2, 3, 0, 3, 2;
  const MeshTopology topology(tetrahedron_vertices(), f);
  for (int v = 0; v < 3; ++v) EXPECT_TRUE(topology.on_boundary(v)) << v;
  EXPECT_FALSE(topology.on_boundary(3));
  EXPECT_EQ(topology.faces_end(3) - topology.faces_begin(3), 3);
}

TEST(MeshTopology, BoundaryOfAPlateWithAHoleIsItsOutlineAndTheHoleRim) {
  const testing::AnalyticSurface s = testing::plate_with_hole();
  const MeshTopology topology(s.vertices, s.faces);
  for (int v = 0; v < static_cast<int>(s.vertices.rows()); ++v) {
    const double y = s.vertices(v, 1), z = s.vertices(v, 2);
    const bool outline = y < 1e-9 || y > 0.4 - 1e-9 || z < 1e-9 || z > 0.3 - 1e-9;
    const bool hole_rim = y > 0.15 - 1e-9 && y < 0.25 + 1e-9 && z > 0.10 - 1e-9 && z < 0.15 + 1e-9;
    EXPECT_EQ(topology.on_boundary(v), outline || hole_rim) << "y " << y << " z " << z;
  }
}

}  // namespace
}  // namespace freecover::surface_detail
