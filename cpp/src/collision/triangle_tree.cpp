#include "collision/triangle_tree.hpp"

#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace freecover::detail {

namespace {

constexpr int kLeafSize = 4;

/// Does the segment p0 + t d (t in [0, 1]) meet `box` grown by `grow` on every side? A point of the box
/// nearer the segment than `grow` lies in that grown box, so a miss means none is.
bool meets(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, const Eigen::AlignedBox3d& box, double grow) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double a = box.min()[i] - grow, b = box.max()[i] + grow;
    if (d[i] == 0.0) {
      if (p0[i] < a || p0[i] > b) return false;
      continue;
    }
    double t0 = (a - p0[i]) / d[i], t1 = (b - p0[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  return true;
}

/// A lower bound on the distance from the segment p0 + t d (t in [0, 1]) to `box`: to the sphere around it.
double sphere_gap(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double dd, const Eigen::AlignedBox3d& box) {
  const Eigen::Vector3d centre = box.center();
  const double t = dd > 0 ? std::clamp((centre - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (p0 + t * d - centre).norm() - 0.5 * box.diagonal().norm();
}

double segment_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                       const Eigen::Vector3d& q1) {
  double s = 0.0, t = 0.0;
  Eigen::Vector3d c0, c1;
  return std::sqrt(fcl::detail::closestPtSegmentSegment<double>(p0, p1, q0, q1, &s, &t, &c0, &c1));
}

/// Does x (in the triangle's plane, or anywhere: the test ignores the offset along n) project inside it?
bool projects_inside(const Eigen::Vector3d& x, const std::array<Eigen::Vector3d, 3>& t, const Eigen::Vector3d& n) {
  for (int i = 0; i < 3; ++i)
    if (n.dot((t[(i + 1) % 3] - t[i]).cross(x - t[i])) < 0) return false;
  return true;
}

}  // namespace

double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                 const std::array<Eigen::Vector3d, 3>& t) {
  // The nearest points lie on an edge of the triangle, or one is an end of the segment over the triangle's
  // inside, or the segment crosses the inside (distance 0). A degenerate triangle is its edges.
  double best = std::min({segment_segment(p0, p1, t[0], t[1]), segment_segment(p0, p1, t[1], t[2]),
                          segment_segment(p0, p1, t[2], t[0])});
  const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
  const double area = n.norm();
  if (!(area > 0)) return best;
  const Eigen::Vector3d unit = n / area;
  const double s0 = unit.dot(p0 - t[0]), s1 = unit.dot(p1 - t[0]);
  if (projects_inside(p0, t, n)) best = std::min(best, std::abs(s0));
  if (projects_inside(p1, t, n)) best = std::min(best, std::abs(s1));
  if ((s0 <= 0) != (s1 <= 0) && projects_inside(p0 + s0 / (s0 - s1) * (p1 - p0), t, n)) return 0.0;
  return best;
}

TriangleTree::TriangleTree(const Vertices& vertices, const Faces& faces) {
  triangles_.resize(static_cast<std::size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) triangles_[static_cast<std::size_t>(f)][k] = vertices.row(faces(f, k)).transpose();
  if (!triangles_.empty()) build(0, static_cast<int>(triangles_.size()));
}

int TriangleTree::build(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (int i = first; i < first + count; ++i) {
    const auto& t = triangles_[static_cast<std::size_t>(i)];
    for (const Eigen::Vector3d& v : t) box.extend(v);
    centres.extend((t[0] + t[1] + t[2]) / 3.0);
  }
  nodes_[static_cast<std::size_t>(index)].box = box;
  if (count <= kLeafSize) {
    nodes_[static_cast<std::size_t>(index)].first = first;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  Eigen::Index axis = 0;
  centres.sizes().maxCoeff(&axis);
  const auto begin = triangles_.begin() + first;
  std::nth_element(begin, begin + count / 2, begin + count, [axis](const auto& x, const auto& y) {
    return x[0][axis] + x[1][axis] + x[2][axis] < y[0][axis] + y[1][axis] + y[2][axis];
  });
  const int left = build(first, count / 2);
  const int right = build(first + count / 2, count - count / 2);
  nodes_[static_cast<std::size_t>(index)].left = left;
  nodes_[static_cast<std::size_t>(index)].right = right;
  return index;
}

double TriangleTree::segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound) const {
  double best = bound;
  if (nodes_.empty()) return best;
  const Eigen::Vector3d d = p1 - p0, mid = 0.5 * (p0 + p1);
  const double dd = d.squaredNorm();
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const Node& node = nodes_[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (sphere_gap(p0, d, dd, node.box) >= best || !meets(p0, d, node.box, best)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        best = std::min(best, segment_triangle_distance(p0, p1, triangles_[static_cast<std::size_t>(i)]));
        if (best <= 0) return 0.0;
      }
      continue;
    }
    // the child nearer the segment's middle last, so it is searched first and tightens `best` sooner
    const double to_left = nodes_[static_cast<std::size_t>(node.left)].box.squaredExteriorDistance(mid);
    const double to_right = nodes_[static_cast<std::size_t>(node.right)].box.squaredExteriorDistance(mid);
    if (to_left < to_right) {
      stack.push_back(node.right);
      stack.push_back(node.left);
    } else {
      stack.push_back(node.left);
      stack.push_back(node.right);
    }
  }
  return best;
}

}  // namespace freecover::detail
