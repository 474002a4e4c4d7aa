#pragma once
/// Triangle mesh arrays as they cross the API: metres, in the frame the caller states.

#include <Eigen/Core>

namespace freecover {

/// Vertex positions, one row (x, y, z) per vertex, metres.
using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// Triangles, one row of three vertex indices per face, counter-clockwise seen from the normal side.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// Throws MeshError naming the first vertex or face at fault: empty mesh, non-finite
/// coordinates, an index outside [0, vertices), or a face with (near) zero area.
void validate_mesh(const Vertices& vertices, const Faces& faces);

/// Unit normal of face f from its winding (right-hand rule), no validation.
Eigen::Vector3d face_normal(const Vertices& vertices, const Faces& faces, int f);

/// Area of face f, square metres.
double face_area(const Vertices& vertices, const Faces& faces, int f);

}  // namespace freecover
