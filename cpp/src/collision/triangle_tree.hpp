#pragma once
// Private to the collision area: distances from capsules and cylinders (around segments) to a static mesh in
// closed form.

#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <vector>

namespace freecover::detail {

using Triangle = std::array<Eigen::Vector3d, 3>;

/// An axis-aligned box tree over a mesh's triangles, in the frame the vertices are given in. FCL answers a
/// capsule against a triangle by GJK; here a segment against a triangle is the least of its ends against the
/// triangle and it against the three edges (or 0 where it crosses the triangle), a few dozen flops.
class TriangleTree {
 public:
  TriangleTree(const Vertices& vertices, const Faces& faces);

  /// The distance (m) from the segment p0 - p1 to the nearest triangle, searched only below `bound` (m):
  /// `bound` when no triangle is nearer; 0 where the segment touches or crosses one. `first`: any distance
  /// below `bound` will do (the search stops at the first triangle nearer than it).
  double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound, bool first = false) const;
  /// The distance (m) from the solid cylinder of `radius` (m) around the segment p0 - p1, its flat ends at p0
  /// and p1, to the nearest triangle, searched only below `bound` (m, > 0): `bound` when no triangle is nearer.
  /// NaN where the capsule around the cylinder touches a triangle (the cylinder itself may or may not).
  /// `first` as for segment_distance.
  double cylinder_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, double bound,
                           bool first = false) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int first = 0, count = 0;  // leaf: triangles [first, first + count)
    int left = -1, right = -1;  // inner node: children
  };
  int build(int first, int count);
  /// The least of leaf(triangle, best so far) over the triangles whose segment distance may be below `bound`;
  /// leaf returns a distance no less than the segment's, or <= 0 or NaN to end the search with that value.
  template <class Leaf>
  double nearest(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound, bool first, Leaf&& leaf) const;

  struct Ball {
    Eigen::Vector3d centre;
    double radius = 0.0;  // m
  };
  std::vector<Triangle> triangles_;  // in tree order
  std::vector<Ball> balls_;          // around each triangle, same order
  std::vector<Node> nodes_;
};

/// Distance (m) from the segment p0 - p1 to the triangle t, exact.
double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Triangle& t);

/// The distance (m) from the segment p0 - p1 to the triangle t, and the parameter s in [0, 1] of a nearest point
/// p0 + s (p1 - p0) on the segment.
struct SegmentNearest {
  double distance = 0.0;
  double s = 0.0;
};
SegmentNearest segment_triangle_nearest(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Triangle& t);

/// Distance (m) from the segment a - b to the flat disk of `radius` (m) centred at `centre` with unit normal `axis`,
/// to 1e-8 of the segment's length (the least point distance along it, which is convex in the parameter), or
/// `below` (m) as soon as the search shows it is no nearer than that.
double segment_disk_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& centre,
                             const Eigen::Vector3d& axis, double radius,
                             double below = std::numeric_limits<double>::infinity());

/// Distance (m) from the solid cylinder of `radius` (m) around the segment p0 - p1 (flat ends at p0, p1) to the
/// triangle t, for a triangle farther than `radius` from the segment (NaN otherwise: it may cut the cylinder).
double cylinder_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, const Triangle& t);

}  // namespace freecover::detail
