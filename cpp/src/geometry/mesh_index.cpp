#include "freecover/geometry/mesh_index.hpp"

#include "freecover/error.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace freecover {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Ray/triangle tests accept barycentric weights down to -kEdgeTolerance, so a ray through an
// edge shared by two faces cannot slip between them through rounding.
constexpr double kEdgeTolerance = 1e-10;
// The far end of each slab interval is widened by this factor: without it rounding can reject a
// box whose face a ray only grazes, and with it the triangles inside, which the ray does hit.
constexpr double kSlabSlack = 1.0 + 1e-12;

Eigen::Vector3d to_eigen(const Kernel::Point_3& p) { return {p.x(), p.y(), p.z()}; }

/// A ray with a unit direction; t is metres along it.
struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
  Eigen::Vector3d inverse_direction;  // 1 / direction per axis, +-inf where it is 0
  double max_t;
};

/// Entry parameter of the ray into the box clipped to [0, t_max], or +inf when it misses.
/// A zero direction component gives infinite slab bounds (a miss when the origin is outside the
/// slab) or NaN (origin on the slab's plane), which std::max / std::min below ignore.
double ray_box_entry(const Ray& ray, const CGAL::Bbox_3& box, double t_max) {
  double t_near = 0.0;
  double t_far = t_max;
  for (int axis = 0; axis < 3; ++axis) {
    double t0 = (box.min_coord(axis) - ray.origin[axis]) * ray.inverse_direction[axis];
    double t1 = (box.max_coord(axis) - ray.origin[axis]) * ray.inverse_direction[axis];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1 * kSlabSlack);
  }
  return t_near <= t_far ? t_near : kInf;
}

/// Squared distance from p to the box (0 inside).
double box_squared_distance(const Eigen::Vector3d& p, const CGAL::Bbox_3& box) {
  double d2 = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    const double below = box.min_coord(axis) - p[axis];
    const double above = p[axis] - box.max_coord(axis);
    const double gap = std::max({below, above, 0.0});
    d2 += gap * gap;
  }
  return d2;
}

/// Barycentric weights of the point of triangle abc closest to p (Ericson, Real-Time Collision
/// Detection, 5.1.5: Voronoi regions of the vertices, then edges, then the interior).
Eigen::Vector3d closest_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denominator = 1.0 / (va + vb + vc);
  const double v = vb * denominator, w = vc * denominator;
  return {1 - v - w, v, w};
}

/// Corners of a tree primitive's triangle, in the face's winding order.
struct Corners {
  Eigen::Vector3d a, b, c;
  explicit Corners(const Triangle& t) : a(to_eigen(t.vertex(0))), b(to_eigen(t.vertex(1))), c(to_eigen(t.vertex(2))) {}
  Eigen::Vector3d at(const Eigen::Vector3d& w) const { return w[0] * a + w[1] * b + w[2] * c; }
};

/// CGAL traversal traits for the nearest ray hit; nearer boxes are visited first and every box
/// beyond the best hit so far is pruned.
class FirstHitTraversal {
 public:
  using Priority = double;

  FirstHitTraversal(TriangleIterator first, double max_t) : first_(first) { best_.distance = max_t; }

  bool go_further() const { return true; }

  void intersection(const Ray& ray, const Primitive& primitive) {
    const Corners t(primitive.datum());
    const Eigen::Vector3d e1 = t.b - t.a, e2 = t.c - t.a;
    const Eigen::Vector3d p = ray.direction.cross(e2);
    const double det = e1.dot(p);
    // A ray (nearly) in the triangle's plane: |cos| of its angle to the normal below 1e-12.
    if (det * det <= 1e-24 * e1.squaredNorm() * e2.squaredNorm()) return;
    const double inv_det = 1.0 / det;
    const Eigen::Vector3d s = ray.origin - t.a;
    const double u = s.dot(p) * inv_det;
    if (u < -kEdgeTolerance || u > 1.0 + kEdgeTolerance) return;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = ray.direction.dot(q) * inv_det;
    if (v < -kEdgeTolerance || u + v > 1.0 + kEdgeTolerance) return;
    const double distance = e2.dot(q) * inv_det;
    if (distance < 0.0 || distance > best_.distance) return;
    best_.face = static_cast<int>(primitive.id() - first_);
    best_.barycentric = {1.0 - u - v, u, v};
    best_.distance = distance;
  }

  template <class Node>
  bool do_intersect(const Ray& ray, const Node& node) const {
    return ray_box_entry(ray, node.bbox(), best_.distance) < kInf;
  }

  template <class Node>
  std::pair<bool, Priority> do_intersect_with_priority(const Ray& ray, const Node& node) const {
    const double entry = ray_box_entry(ray, node.bbox(), best_.distance);
    return {entry < kInf, -entry};
  }

  /// The nearest hit, without its point; face -1 when nothing was hit.
  const SurfacePoint& best() const { return best_; }

 private:
  TriangleIterator first_;
  SurfacePoint best_;
};

/// CGAL traversal traits for the closest point; nearer boxes first, boxes farther than the best
/// point so far are pruned. Needs no hint, hence no kd-tree (whose queries allocate).
class ClosestPointTraversal {
 public:
  using Priority = double;

  explicit ClosestPointTraversal(TriangleIterator first) : first_(first) {}

  bool go_further() const { return true; }

  void intersection(const Eigen::Vector3d& query, const Primitive& primitive) {
    const Corners t(primitive.datum());
    const Eigen::Vector3d w = closest_barycentric(query, t.a, t.b, t.c);
    const Eigen::Vector3d point = t.at(w);
    const double d2 = (point - query).squaredNorm();
    if (d2 >= best_squared_distance_) return;
    best_squared_distance_ = d2;
    best_.face = static_cast<int>(primitive.id() - first_);
    best_.barycentric = w;
    best_.point = point;
  }

  template <class Node>
  bool do_intersect(const Eigen::Vector3d& query, const Node& node) const {
    return box_squared_distance(query, node.bbox()) < best_squared_distance_;
  }

  template <class Node>
  std::pair<bool, Priority> do_intersect_with_priority(const Eigen::Vector3d& query, const Node& node) const {
    const double d2 = box_squared_distance(query, node.bbox());
    return {d2 < best_squared_distance_, -d2};
  }

  SurfacePoint result() const {
    SurfacePoint out = best_;
    out.distance = std::sqrt(best_squared_distance_);
    return out;
  }

 private:
  TriangleIterator first_;
  SurfacePoint best_;
  double best_squared_distance_ = kInf;
};

void require_finite(const Eigen::Vector3d& v, const char* what) {
  if (!v.allFinite()) throw InvalidInputError(std::string(what) + " has a non-finite coordinate");
}

}  // namespace

struct MeshIndex::Impl {
  Vertices vertices;
  Faces faces;
  std::vector<Eigen::Vector3d> normals;
  std::vector<Eigen::Vector3d> vertex_normals;  // area-weighted over the faces around each vertex, unit
  double area = 0.0;
  std::vector<Triangle> triangles;  // the tree's primitives point into this: never resize it
  Tree tree;

  Impl(VerticesRef v, FacesRef f) : vertices(v), faces(f) {
    const int n = static_cast<int>(faces.rows());
    normals.reserve(n);
    triangles.reserve(n);
    for (int i = 0; i < n; ++i) {
      normals.push_back(freecover::face_normal(vertices, faces, i));
      area += face_area(vertices, faces, i);
      triangles.emplace_back(corner(i, 0), corner(i, 1), corner(i, 2));
    }
    vertex_normals.assign(vertices.rows(), Eigen::Vector3d::Zero());
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) vertex_normals[faces(i, c)] += face_area(vertices, faces, i) * normals[i];
    for (Eigen::Vector3d& normal : vertex_normals)
      if (normal.norm() > 0) normal.normalize();
    tree.insert(triangles.cbegin(), triangles.cend());
    // Build now, not lazily on the first query, so that queries never write to the tree.
    tree.build();
    // closest_point uses its own traversal, which needs no hint: skip CGAL's kd-tree of hints.
    tree.do_not_accelerate_distance_queries();
  }

  Kernel::Point_3 corner(int f, int c) const {
    const auto row = vertices.row(faces(f, c));
    return {row[0], row[1], row[2]};
  }

  void check_face(int face) const {
    if (face < 0 || face >= faces.rows())
      throw InvalidInputError("face " + std::to_string(face) + " is out of range: the mesh has " +
                              std::to_string(faces.rows()) + " faces");
  }
};

MeshIndex::MeshIndex(VerticesRef vertices, FacesRef faces) {
  validate_mesh(vertices, faces);
  impl_ = std::make_unique<Impl>(vertices, faces);
}

MeshIndex::~MeshIndex() = default;
MeshIndex::MeshIndex(MeshIndex&&) noexcept = default;
MeshIndex& MeshIndex::operator=(MeshIndex&&) noexcept = default;

std::optional<SurfacePoint> MeshIndex::first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                                 double max_distance) const {
  require_finite(origin, "ray origin");
  require_finite(direction, "ray direction");
  const double length = direction.norm();
  if (!(length > 0.0)) throw InvalidInputError("ray direction is the zero vector");
  if (!(max_distance >= 0.0))
    throw InvalidInputError("ray max_distance must be >= 0, got " + std::to_string(max_distance));

  const Eigen::Vector3d unit = direction / length;
  const Ray ray{origin, unit, unit.cwiseInverse(), max_distance};
  FirstHitTraversal traversal(impl_->triangles.cbegin(), ray.max_t);
  impl_->tree.traversal_with_priority(ray, traversal);
  SurfacePoint hit = traversal.best();
  if (hit.face < 0) return std::nullopt;
  hit.point = Corners(impl_->triangles[hit.face]).at(hit.barycentric);
  return hit;
}

SurfacePoint MeshIndex::closest_point(const Eigen::Vector3d& p) const {
  require_finite(p, "query point");
  ClosestPointTraversal traversal(impl_->triangles.cbegin());
  impl_->tree.traversal_with_priority(p, traversal);
  return traversal.result();
}

Eigen::Vector3d MeshIndex::barycentric(int face, const Eigen::Vector3d& p) const {
  impl_->check_face(face);
  const Corners t(impl_->triangles[face]);
  // Least-squares weights in the face's plane, which is the barycentric of p's projection.
  const Eigen::Vector3d e1 = t.b - t.a, e2 = t.c - t.a, ap = p - t.a;
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const double d1p = e1.dot(ap), d2p = e2.dot(ap);
  const double denominator = d11 * d22 - d12 * d12;
  const double v = (d22 * d1p - d12 * d2p) / denominator;
  const double w = (d11 * d2p - d12 * d1p) / denominator;
  return {1.0 - v - w, v, w};
}

const Eigen::Vector3d& MeshIndex::face_normal(int face) const {
  impl_->check_face(face);
  return impl_->normals[face];
}

Eigen::Vector3d MeshIndex::surface_normal(int face, const Eigen::Vector3d& barycentric) const {
  impl_->check_face(face);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) sum += barycentric[c] * impl_->vertex_normals[impl_->faces(face, c)];
  // Opposite vertex normals (a fold, or faces wound both ways) cancel: the face's own normal then.
  return sum.norm() > 1e-6 ? Eigen::Vector3d(sum.normalized()) : impl_->normals[face];
}

const Vertices& MeshIndex::vertices() const { return impl_->vertices; }
const Faces& MeshIndex::faces() const { return impl_->faces; }
int MeshIndex::num_faces() const { return static_cast<int>(impl_->faces.rows()); }
double MeshIndex::area() const { return impl_->area; }

}  // namespace freecover
