#pragma once
/// Spatial queries on a triangle mesh (CGAL AABB tree): ray casts, closest points, barycentric lookup.

#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>

namespace freecover {

/// A point on the mesh: the face it lies in, its barycentric weights there and its position.
struct SurfacePoint {
  int face = -1;                                   ///< face index into the mesh
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of the face's 3 vertices, sum 1
  Eigen::Vector3d point = Eigen::Vector3d::Zero();        ///< position, metres, mesh frame
  double distance = 0.0;  ///< metres: along the ray for first_hit, to the query point for closest_point
};

/// Immutable index over a triangle mesh. Build once, query from many threads:
/// queries are const, allocation-free and thread-safe. A moved-from index may only be destroyed or assigned to.
class MeshIndex {
 public:
  /// Validates (validate_mesh) and copies the mesh, then builds the tree. Throws MeshError.
  MeshIndex(VerticesRef vertices, FacesRef faces);
  ~MeshIndex();
  MeshIndex(MeshIndex&&) noexcept;
  MeshIndex& operator=(MeshIndex&&) noexcept;
  MeshIndex(const MeshIndex&) = delete;
  MeshIndex& operator=(const MeshIndex&) = delete;

  /// First face hit by the ray origin + t * direction, 0 <= t <= max_distance (direction need not be unit; t in metres along the unit direction).
  /// Faces are hit from either side. Throws InvalidInputError for a non-finite origin, a zero or non-finite direction, or a negative max_distance.
  std::optional<SurfacePoint> first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                        double max_distance = std::numeric_limits<double>::infinity()) const;

  /// Closest point of the mesh to p (mesh frame, metres). Throws InvalidInputError when p is not finite.
  SurfacePoint closest_point(const Eigen::Vector3d& p) const;

  /// Barycentric weights of p (projected onto the face's plane) in face f; may lie outside [0, 1]. Throws InvalidInputError for a face out of range.
  Eigen::Vector3d barycentric(int face, const Eigen::Vector3d& p) const;

  /// Unit normal of face f (winding order), computed once at construction. Throws InvalidInputError for a face out of range.
  const Eigen::Vector3d& face_normal(int face) const;

  /// The surface's unit normal at a point of face f with barycentric weights w (winding side): the
  /// vertex normals (area-weighted means of the faces around each vertex) interpolated across the face.
  /// A faceted mesh stands for a smooth part, so the normal varies continuously over face edges instead
  /// of jumping by the facet angle (which no tool axis could follow within alpha on a coarse mesh).
  /// Throws InvalidInputError for a face out of range.
  Eigen::Vector3d surface_normal(int face, const Eigen::Vector3d& barycentric) const;

  /// The mesh as given, metres.
  const Vertices& vertices() const;
  const Faces& faces() const;
  int num_faces() const;
  /// Total area, square metres.
  double area() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace freecover
