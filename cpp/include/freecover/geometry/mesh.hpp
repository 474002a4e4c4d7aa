#pragma once
/// Triangle mesh arrays as they cross the API: metres, in the frame the caller states.

#include <Eigen/Core>

namespace freecover {

/// Vertex positions, one row (x, y, z) per vertex, metres.
using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// Triangles, one row of three vertex indices per face, counter-clockwise seen from the normal side.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Read-only views that accept a Vertices / Faces or a map of caller memory (numpy) without a copy.
using VerticesRef = Eigen::Ref<const Vertices>;
using FacesRef = Eigen::Ref<const Faces>;

/// Throws MeshError naming the first vertex or face at fault: empty mesh, non-finite
/// coordinates, an index outside [0, vertices), or a face with (near) zero area
/// (below 1e-12 times the squared bounding-box diagonal).
void validate_mesh(VerticesRef vertices, FacesRef faces);

/// Unit normal of face f from its winding (right-hand rule), no validation.
Eigen::Vector3d face_normal(VerticesRef vertices, FacesRef faces, int f);

/// Area of face f, square metres, no validation.
double face_area(VerticesRef vertices, FacesRef faces, int f);

}  // namespace freecover
