#pragma once
// Plane sections of a triangle mesh chained into ordered polylines (private to surface/).
#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <vector>

namespace freecover::surface_detail {

/// An ordered polyline on the mesh. A closed one repeats its first point at the end.
struct Polyline {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> faces;  ///< faces[i] holds the segment points[i] -> points[i + 1]
  bool closed = false;
  double length() const;
};

/// The section of the mesh by the plane {x : normal . x = offset} (normal: unit), one polyline per
/// connected piece, in the frame of `vertices`. A vertex within `tolerance` (m) of the plane lies on
/// it (its point of the section is its projection onto the plane), and counts as lying below it, so a
/// plane through a boundary at the bottom of the part still yields that boundary, whatever the
/// rounding or the noise within the tolerance; if that gives nothing (the plane touches the part's
/// top), vertices on the plane count as above.
std::vector<Polyline> plane_section(const Vertices& vertices, const Faces& faces, const Eigen::Vector3d& normal,
                                    double offset, double tolerance);

/// The parts of the polylines where direction . x >= 0 (a half-plane through the origin), cut where
/// they cross its edge.
std::vector<Polyline> clip_to_half_space(const std::vector<Polyline>& polylines, const Eigen::Vector3d& direction);

/// Shortest distance from p to the polyline, metres.
double distance_to(const Polyline& polyline, const Eigen::Vector3d& p);

/// Reorders the polyline so that it starts where it comes nearest to p: the nearer end of an open
/// polyline, the nearest point of a closed one (direction kept).
void start_near(Polyline& polyline, const Eigen::Vector3d& p);

}  // namespace freecover::surface_detail
