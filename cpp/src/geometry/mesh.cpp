#include "freecover/geometry/mesh.hpp"

#include "freecover/error.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <string>

namespace freecover {

namespace {

Eigen::Vector3d vertex(VerticesRef vertices, FacesRef faces, int f, int corner) {
  return vertices.row(faces(f, corner)).transpose();
}

/// Twice the area vector of face f (cross product of two edges).
Eigen::Vector3d doubled_area_vector(VerticesRef vertices, FacesRef faces, int f) {
  const Eigen::Vector3d a = vertex(vertices, faces, f, 0);
  return (vertex(vertices, faces, f, 1) - a).cross(vertex(vertices, faces, f, 2) - a);
}

void check_vertices_finite(VerticesRef vertices) {
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    if (!vertices.row(i).allFinite())
      throw MeshError("vertex " + std::to_string(i) + " has a non-finite coordinate");
}

void check_indices(FacesRef faces, Eigen::Index num_vertices) {
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (faces(f, c) < 0 || faces(f, c) >= num_vertices)
        throw MeshError("face " + std::to_string(f) + " references vertex " + std::to_string(faces(f, c)) +
                        " but the mesh has " + std::to_string(num_vertices) + " vertices");
}

void check_areas(VerticesRef vertices, FacesRef faces) {
  const double diagonal = (vertices.colwise().maxCoeff() - vertices.colwise().minCoeff()).norm();
  // Relative to the part's size so the test means the same in any unit. Rounding noise on the
  // area of three collinear vertices is ~1e-16 diagonal^2; 1e-12 diagonal^2 sits well above it
  // and still admits faces whose edges are a millionth of the part's size.
  const double min_area = 1e-12 * diagonal * diagonal;
  for (int f = 0; f < static_cast<int>(faces.rows()); ++f) {
    const double area = face_area(vertices, faces, f);
    if (!(area > min_area)) {
      char text[96];
      std::snprintf(text, sizeof text, "face %d is degenerate (area %.3g m^2)", f, area);
      throw MeshError(text);
    }
  }
}

}  // namespace

void validate_mesh(VerticesRef vertices, FacesRef faces) {
  if (vertices.rows() == 0 || faces.rows() == 0)
    throw MeshError("mesh is empty (" + std::to_string(vertices.rows()) + " vertices, " +
                    std::to_string(faces.rows()) + " faces)");
  check_vertices_finite(vertices);
  check_indices(faces, vertices.rows());
  check_areas(vertices, faces);
}

Eigen::Vector3d face_normal(VerticesRef vertices, FacesRef faces, int f) {
  return doubled_area_vector(vertices, faces, f).normalized();
}

double face_area(VerticesRef vertices, FacesRef faces, int f) {
  return 0.5 * doubled_area_vector(vertices, faces, f).norm();
}

}  // namespace freecover
