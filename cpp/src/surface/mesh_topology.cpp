#include "surface/mesh_topology.hpp"

#include <algorithm>

namespace freecover::surface_detail {

MeshTopology::MeshTopology(const Vertices& vertices, const Faces& faces) {
  const int num_vertices = static_cast<int>(vertices.rows());
  const int num_faces = static_cast<int>(faces.rows());

  offsets_.assign(num_vertices + 1, 0);
  for (int f = 0; f < num_faces; ++f)
    for (int c = 0; c < 3; ++c) ++offsets_[faces(f, c) + 1];
  for (int v = 0; v < num_vertices; ++v) offsets_[v + 1] += offsets_[v];
  incident_.resize(offsets_.back());
  std::vector<int> fill(offsets_.begin(), offsets_.end() - 1);
  for (int f = 0; f < num_faces; ++f)
    for (int c = 0; c < 3; ++c) incident_[fill[faces(f, c)]++] = f;

  face_normals_.resize(num_faces);
  face_areas_.resize(num_faces);
  vertex_normals_.assign(num_vertices, Eigen::Vector3d::Zero());
  for (int f = 0; f < num_faces; ++f) {
    const Eigen::Vector3d doubled = doubled_area_vector(vertices, faces, f);
    face_areas_[f] = 0.5 * doubled.norm();
    face_normals_[f] = doubled.normalized();
    for (int c = 0; c < 3; ++c) vertex_normals_[faces(f, c)] += doubled;  // area weighting
  }
  for (auto& n : vertex_normals_) n.normalize();

  // An edge is a boundary edge when exactly one face uses it. Counted around each vertex (how many of
  // its faces reach each neighbour): linear, where a sort of all 3n edges is n log n.
  on_boundary_.assign(num_vertices, 0);
  std::vector<int> around;
  for (int v = 0; v < num_vertices; ++v) {
    around.clear();
    for (const int* f = faces_begin(v); f != faces_end(v); ++f)
      for (int c = 0; c < 3; ++c)
        if (faces(*f, c) == v) {
          around.push_back(faces(*f, (c + 1) % 3));
          around.push_back(faces(*f, (c + 2) % 3));
        }
    std::sort(around.begin(), around.end());
    for (std::size_t i = 0; i < around.size() && !on_boundary_[v];) {
      std::size_t j = i + 1;
      while (j < around.size() && around[j] == around[i]) ++j;
      on_boundary_[v] = j - i == 1;
      i = j;
    }
  }
}

}  // namespace freecover::surface_detail
