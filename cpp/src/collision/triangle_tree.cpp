#include "collision/triangle_tree.hpp"

#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace freecover::detail {

namespace {

constexpr int kLeafSize = 4;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

/// The distance from the segment p0 + t d (t in [0, 1], dd = |d|^2) to the ball of `radius` around `centre`
/// (negative inside it): a lower bound on its distance to anything in the ball.
double ball_gap(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double dd, const Eigen::Vector3d& centre, double radius) {
  const double t = dd > 0 ? std::clamp((centre - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (p0 + t * d - centre).norm() - radius;
}

/// A lower bound on the distance from the segment p0 + t d (t in [0, 1]) to `box`: to the sphere around it.
double sphere_gap(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double dd, const Eigen::AlignedBox3d& box) {
  return ball_gap(p0, d, dd, box.center(), 0.5 * box.diagonal().norm());
}

/// The distance between the segments p0 - p1 and q0 - q1, and the parameter along p0 - p1 of a nearest point.
SegmentNearest segment_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                               const Eigen::Vector3d& q1) {
  double s = 0.0, t = 0.0;
  Eigen::Vector3d c0, c1;
  const double squared = fcl::detail::closestPtSegmentSegment<double>(p0, p1, q0, q1, &s, &t, &c0, &c1);
  return {std::sqrt(squared), s};
}

/// Distance (m) from the point x to the segment a - b.
double point_segment_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double dd = d.squaredNorm();
  const double t = dd > 0 ? std::clamp((x - a).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (a + t * d - x).norm();
}

/// Does x (in the triangle's plane, or anywhere: the test ignores the offset along n) project inside it?
bool projects_inside(const Eigen::Vector3d& x, const Triangle& t, const Eigen::Vector3d& n) {
  for (int i = 0; i < 3; ++i)
    if (n.dot((t[(i + 1) % 3] - t[i]).cross(x - t[i])) < 0) return false;
  return true;
}

}  // namespace

SegmentNearest segment_triangle_nearest(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Triangle& t) {
  // The nearest points lie on an edge of the triangle, or one is an end of the segment over the triangle's
  // inside, or the segment crosses the inside (distance 0). A degenerate triangle is its edges.
  SegmentNearest best = segment_segment(p0, p1, t[0], t[1]);
  for (int i = 1; i < 3; ++i) {
    const SegmentNearest e = segment_segment(p0, p1, t[i], t[(i + 1) % 3]);
    if (e.distance < best.distance) best = e;
  }
  const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
  const double area = n.norm();
  if (!(area > 0)) return best;
  const Eigen::Vector3d unit = n / area;
  const double s0 = unit.dot(p0 - t[0]), s1 = unit.dot(p1 - t[0]);
  if (std::abs(s0) < best.distance && projects_inside(p0, t, n)) best = {std::abs(s0), 0.0};
  if (std::abs(s1) < best.distance && projects_inside(p1, t, n)) best = {std::abs(s1), 1.0};
  if ((s0 <= 0) != (s1 <= 0) && projects_inside(p0 + s0 / (s0 - s1) * (p1 - p0), t, n)) return {0.0, s0 / (s0 - s1)};
  return best;
}

double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Triangle& t) {
  return segment_triangle_nearest(p0, p1, t).distance;
}

namespace {

/// Squared distance (m^2) from the point p to the flat disk of `radius` centred at `centre` with unit normal
/// `axis` (squared: the minimisation below needs only its order, and a root per step was its main cost).
double point_disk_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, const Eigen::Vector3d& axis,
                                   double radius) {
  const Eigen::Vector3d w = p - centre;
  const double along = w.dot(axis);
  const double out = (w - along * axis).norm() - radius;
  return out <= 0 ? along * along : out * out + along * along;
}

/// Distance (m) from the disk to the triangle t, for a disk that does not touch it, or any value >= `below` (m)
/// where it is no nearer. The nearest points are a point of an edge of t and its nearest point of the disk, or a
/// point of the disk over t's inside: the rim point lowest toward t's plane on either side of it (or, for a disk
/// parallel to it, any point: the centre). Every candidate is the distance of a point of the disk to a point of t,
/// so the least is the distance.
double disk_triangle_distance(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, double radius, const Triangle& t,
                              double below) {
  double best = below;
  for (int i = 0; i < 3; ++i)  // an edge no nearer the centre than radius + best cannot be nearer the disk than best
    if (point_segment_distance(centre, t[i], t[(i + 1) % 3]) - radius < best)
      best = std::min(best, segment_disk_distance(t[i], t[(i + 1) % 3], centre, axis, radius, best));
  const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
  const double area = n.norm();
  if (!(area > 0)) return best;
  const Eigen::Vector3d unit = n / area, across = unit - unit.dot(axis) * axis;
  const double across_norm = across.norm();
  std::array<Eigen::Vector3d, 3> points{centre, centre, centre};
  if (across_norm > 0) {
    points[1] -= radius / across_norm * across;
    points[2] += radius / across_norm * across;
  }
  for (const Eigen::Vector3d& x : points)
    if (projects_inside(x, t, n)) best = std::min(best, std::abs(unit.dot(x - t[0])));
  return best;
}

}  // namespace

double segment_disk_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& centre,
                             const Eigen::Vector3d& axis, double radius, double below) {
  const auto at = [&](double u) { return point_disk_distance_squared(a + u * (b - a), centre, axis, radius); };
  constexpr double kGolden = 0.6180339887498949;
  constexpr int kSteps = 39;  // 0.618^39 < 1e-8 of the segment
  // A point's distance to the disk changes no faster than the point moves, so no point of [lo, hi] is nearer
  // than a sample there less the segment's length times the sample's farthest reach in the bracket.
  const double length = (b - a).norm();
  const auto beyond = [&](double x, double f, double lo, double hi) {
    return std::isfinite(below) && std::sqrt(f) - length * std::max(x - lo, hi - x) >= below;
  };
  double lo = 0.0, hi = 1.0, x1 = hi - kGolden, x2 = lo + kGolden, f1 = at(x1), f2 = at(x2);
  for (int i = 0; i < kSteps; ++i) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - kGolden * (hi - lo), f1 = at(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + kGolden * (hi - lo), f2 = at(x2);
    }
    if (beyond(x1, f1, lo, hi) || beyond(x2, f2, lo, hi)) return below;  // (the minimum lies in the bracket)
  }
  return std::sqrt(std::min({at(0.0), at(1.0), f1, f2}));
}

namespace {

/// cylinder_triangle_distance, or any value >= `below` (m, measured from the axis: the cylinder's distance plus
/// its radius) where the triangle is no nearer than that.
double cylinder_triangle_below(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, const Triangle& t,
                               double below) {
  // A point of the cylinder is within `radius` of the axis, so a triangle farther than that does not touch it.
  // A nearest point of the axis inside the segment gives a nearest point of the side at `radius` toward the
  // triangle, and the side's other points are no nearer; else the nearest points are on an end disk.
  const SegmentNearest axis = segment_triangle_nearest(p0, p1, t);
  const double length = (p1 - p0).norm();
  if (!(axis.distance > radius) || !(length > 0)) return kNaN;
  if (axis.distance >= below || (axis.s > 0 && axis.s < 1)) return axis.distance;
  const Eigen::Vector3d unit = (p1 - p0) / length;
  const bool near_p0 = axis.s <= 0;
  double best = radius + disk_triangle_distance(near_p0 ? p0 : p1, unit, radius, t, below - radius);
  const Eigen::Vector3d& other = near_p0 ? p1 : p0;
  if (segment_triangle_distance(other, other, t) < std::min(best, below))
    best = std::min(best, radius + disk_triangle_distance(other, unit, radius, t, std::min(best, below) - radius));
  return best;
}

}  // namespace

double cylinder_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, const Triangle& t) {
  return cylinder_triangle_below(p0, p1, radius, t, kInf) - radius;
}

TriangleTree::TriangleTree(const Vertices& vertices, const Faces& faces) {
  triangles_.resize(static_cast<std::size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) triangles_[static_cast<std::size_t>(f)][k] = vertices.row(faces(f, k)).transpose();
  if (!triangles_.empty()) build(0, static_cast<int>(triangles_.size()));
  for (const Triangle& t : triangles_) {
    const Eigen::Vector3d centre = (t[0] + t[1] + t[2]) / 3.0;
    balls_.push_back({centre, std::max({(t[0] - centre).norm(), (t[1] - centre).norm(), (t[2] - centre).norm()})});
  }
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

template <class Leaf>
double TriangleTree::nearest(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound, bool first,
                             Leaf&& leaf) const {
  double best = bound;
  if (nodes_.empty()) return best;
  const Eigen::Vector3d d = p1 - p0, mid = 0.5 * (p0 + p1);
  const double dd = d.squaredNorm();
  // Depth-first: at most one deferred child per level, and a median split halves every level.
  std::array<int, 64> stack{0};
  std::size_t size = 1;
  while (size > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[--size])];
    if (sphere_gap(p0, d, dd, node.box) >= best || !meets(p0, d, node.box, best)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Ball& ball = balls_[static_cast<std::size_t>(i)];
        if (ball_gap(p0, d, dd, ball.centre, ball.radius) >= best) continue;  // no nearer than the best so far
        const double here = leaf(triangles_[static_cast<std::size_t>(i)], best);
        if (!(here > 0)) return here;
        best = std::min(best, here);
        if (first && best < bound) return best;
      }
      continue;
    }
    // the child nearer the segment's middle last, so it is searched first and tightens `best` sooner
    const double to_left = nodes_[static_cast<std::size_t>(node.left)].box.squaredExteriorDistance(mid);
    const double to_right = nodes_[static_cast<std::size_t>(node.right)].box.squaredExteriorDistance(mid);
    stack[size++] = to_left < to_right ? node.right : node.left;
    stack[size++] = to_left < to_right ? node.left : node.right;
  }
  return best;
}

double TriangleTree::segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double bound, bool first) const {
  return nearest(p0, p1, bound, first, [&](const Triangle& t, double) { return segment_triangle_distance(p0, p1, t); });
}

double TriangleTree::cylinder_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius, double bound,
                                       bool first) const {
  // searched in distances from the axis (the cylinder's plus its radius), which the segment's bound from below
  const double grown = bound + radius;
  const double d = nearest(p0, p1, grown, first,
                           [&](const Triangle& t, double below) { return cylinder_triangle_below(p0, p1, radius, t, below); });
  return d >= grown ? bound : d - radius;  // (bound + r) - r may round below bound; NaN stays NaN
}

}  // namespace freecover::detail
