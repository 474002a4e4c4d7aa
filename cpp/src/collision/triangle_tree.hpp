#pragma once
// Private to the collision area: distances from segments (capsules' axes) to a static mesh in closed form.

#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace freecover::detail {

/// An axis-aligned box tree over a mesh's triangles, in the frame the vertices are given in. FCL answers a
/// capsule against a triangle by GJK; here a segment against a triangle is the least of its ends against the
/// triangle and it against the three edges (or 0 where it crosses the triangle), a few dozen flops.
class TriangleTree {
 public:
  TriangleTree(const Vertices& vertices, const Faces& faces);

  /// The distance (m) from the segment p0 - p1 to the nearest triangle, searched only below `bound` (m):
  /// `bound` when no triangle is nearer; 0 where the segment touches or crosses one.
  double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int first = 0, count = 0;  // leaf: triangles [first, first + count)
    int left = -1, right = -1;  // inner node: children
  };
  int build(int first, int count);

  std::vector<std::array<Eigen::Vector3d, 3>> triangles_;  // in tree order
  std::vector<Node> nodes_;
};

/// Distance (m) from the segment p0 - p1 to the triangle t, exact.
double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const std::array<Eigen::Vector3d, 3>& t);

}  // namespace freecover::detail
