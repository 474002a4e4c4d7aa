#pragma once
// Vertex-face adjacency, boundary flags and vertex normals of a triangle mesh (private to surface/).
#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <algorithm>
#include <cstdint>
#include <vector>

namespace freecover::surface_detail {

/// A key for the undirected edge between vertices a and b (the same for (a, b) and (b, a)).
inline std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (hi << 32) | lo;
}

/// Twice the area vector of face f (the cross product of its edges from corner 0): along its normal
/// (winding order), twice its area long, m^2, in the frame of the vertices given.
inline Eigen::Vector3d doubled_area_vector(const Vertices& vertices, const Faces& faces, int f) {
  const Eigen::Vector3d a = vertices.row(faces(f, 0));
  return (Eigen::Vector3d(vertices.row(faces(f, 1))) - a).cross(Eigen::Vector3d(vertices.row(faces(f, 2))) - a);
}

/// Adjacency built once per mesh; read-only afterwards.
class MeshTopology {
 public:
  /// Every face has three distinct vertices (MeshIndex rejects degenerate faces).
  MeshTopology(const Vertices& vertices, const Faces& faces);

  /// Faces incident to vertex v, as a [begin, end) range of face indices in increasing order.
  const int* faces_begin(int v) const { return incident_.data() + offsets_[v]; }
  const int* faces_end(int v) const { return incident_.data() + offsets_[v + 1]; }
  /// True when v lies on an edge used by a single face.
  bool on_boundary(int v) const { return on_boundary_[v] != 0; }
  /// Area-weighted unit normal at v (winding order), in the frame of the vertices given.
  const Eigen::Vector3d& vertex_normal(int v) const { return vertex_normals_[v]; }
  /// Unit normal of face f (winding order).
  const Eigen::Vector3d& face_normal(int f) const { return face_normals_[f]; }
  double face_area(int f) const { return face_areas_[f]; }

 private:
  std::vector<int> offsets_;
  std::vector<int> incident_;
  std::vector<char> on_boundary_;
  std::vector<Eigen::Vector3d> vertex_normals_;
  std::vector<Eigen::Vector3d> face_normals_;
  std::vector<double> face_areas_;
};

}  // namespace freecover::surface_detail
