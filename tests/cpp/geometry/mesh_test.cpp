// validate_mesh names the first vertex or face at fault; face_normal and face_area on known triangles.
#include "geometry/test_meshes.hpp"

#include <freecover/error.hpp>
#include <freecover/geometry/mesh.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace freecover {
namespace {

/// Runs validate_mesh and returns its MeshError message, or "" when it accepts the mesh.
std::string validation_message(const Vertices& v, const Faces& f) {
  try {
    validate_mesh(v, f);
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

/// A strip of `n` unit-width quads (2n triangles) along x.
test::TestMesh strip(int n) {
  test::TestMesh m;
  m.vertices.resize(2 * (n + 1), 3);
  for (int i = 0; i <= n; ++i) {
    m.vertices.row(2 * i) << i, 0, 0;
    m.vertices.row(2 * i + 1) << i, 1, 0;
  }
  m.faces.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    m.faces.row(2 * i) << 2 * i, 2 * i + 2, 2 * i + 1;
    m.faces.row(2 * i + 1) << 2 * i + 1, 2 * i + 2, 2 * i + 3;
  }
  return m;
}

TEST(ValidateMesh, AcceptsCubeAndSphere) {
  const auto cube = test::unit_cube();
  EXPECT_NO_THROW(validate_mesh(cube.vertices, cube.faces));
  const auto sphere = test::icosphere(2);
  EXPECT_NO_THROW(validate_mesh(sphere.vertices, sphere.faces));
}

TEST(ValidateMesh, EmptyMesh) {
  const auto cube = test::unit_cube();
  EXPECT_EQ(validation_message(Vertices(0, 3), Faces(0, 3)), "mesh is empty (0 vertices, 0 faces)");
  EXPECT_EQ(validation_message(cube.vertices, Faces(0, 3)), "mesh is empty (8 vertices, 0 faces)");
}

TEST(ValidateMesh, NamesNonFiniteVertex) {
  auto m = strip(10);
  m.vertices(12, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validation_message(m.vertices, m.faces), "vertex 12 has a non-finite coordinate");
  m.vertices(12, 1) = 1.0;
  m.vertices(5, 2) = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(validation_message(m.vertices, m.faces), "vertex 5 has a non-finite coordinate");
}

TEST(ValidateMesh, NamesFaceWithIndexOutOfRange) {
  auto m = strip(400);  // 802 vertices
  m.vertices.conservativeResize(800, 3);
  m.faces.conservativeResize(396, 3);  // faces up to 395 use vertices < 800
  m.faces(7, 2) = 900;
  EXPECT_EQ(validation_message(m.vertices, m.faces), "face 7 references vertex 900 but the mesh has 800 vertices");
  m.faces(7, 2) = 10;
  m.faces(3, 0) = -1;
  EXPECT_EQ(validation_message(m.vertices, m.faces), "face 3 references vertex -1 but the mesh has 800 vertices");
}

TEST(ValidateMesh, NamesDegenerateFace) {
  auto m = strip(5);
  m.faces(3, 2) = m.faces(3, 0);  // a repeated vertex
  EXPECT_EQ(validation_message(m.vertices, m.faces), "face 3 is degenerate (area 0 m^2)");

  m = strip(5);  // face 4 is (4, 6, 5): move vertex 5 onto the edge 4-6
  m.vertices.row(5) = 0.5 * (m.vertices.row(4) + m.vertices.row(6));
  EXPECT_EQ(validation_message(m.vertices, m.faces).rfind("face 4 is degenerate (area ", 0), 0u);
}

TEST(ValidateMesh, DegenerateThresholdIsRelativeToSize) {
  // The same mesh at the scale of a micrometre is valid: only the shape decides.
  const auto tiny = test::icosphere(2, 1e-6);
  EXPECT_NO_THROW(validate_mesh(tiny.vertices, tiny.faces));
  // A sliver whose height is 1e-14 of the part's size is degenerate.
  Vertices v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 1e-14, 0;
  Faces f(2, 3);
  f << 0, 1, 2, 0, 1, 3;
  EXPECT_EQ(validation_message(v, f), "face 1 is degenerate (area 5e-15 m^2)");
}

TEST(FaceGeometry, NormalAndAreaOfKnownTriangle) {
  Vertices v(3, 3);
  v << 0, 0, 0, 2, 0, 0, 0, 3, 0;
  Faces f(1, 3);
  f << 0, 1, 2;
  EXPECT_DOUBLE_EQ(face_area(v, f, 0), 3.0);
  EXPECT_TRUE(face_normal(v, f, 0).isApprox(Eigen::Vector3d(0, 0, 1)));
  f << 0, 2, 1;
  EXPECT_TRUE(face_normal(v, f, 0).isApprox(Eigen::Vector3d(0, 0, -1)));
}

TEST(FaceGeometry, CubeNormalsPointOutward) {
  const auto cube = test::unit_cube();
  double area = 0;
  for (int f = 0; f < 12; ++f) {
    const Eigen::Vector3d centroid =
        (cube.vertices.row(cube.faces(f, 0)) + cube.vertices.row(cube.faces(f, 1)) + cube.vertices.row(cube.faces(f, 2)))
            .transpose() / 3.0;
    const Eigen::Vector3d outward = centroid - Eigen::Vector3d::Constant(0.5);
    const Eigen::Vector3d n = face_normal(cube.vertices, cube.faces, f);
    EXPECT_NEAR(n.norm(), 1.0, 1e-15);
    EXPECT_GT(n.dot(outward), 0.0) << "face " << f;
    area += face_area(cube.vertices, cube.faces, f);
  }
  EXPECT_DOUBLE_EQ(area, 6.0);
}

}  // namespace
}  // namespace freecover
