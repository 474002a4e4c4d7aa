#include "surface/guide_curve.hpp"
#include "geometry/angle.hpp"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>

namespace freecover::surface_detail {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Segment = Kernel::Segment_3;
using SegmentIterator = std::vector<Segment>::const_iterator;
using Primitive = CGAL::AABB_segment_primitive<Kernel, SegmentIterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

using detail::cross2;
double signed_angle(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(cross2(from, to), from.dot(to));
}
Eigen::Vector2d left_of(const Eigen::Vector2d& t) { return {-t.y(), t.x()}; }
}  // namespace

struct GuideCurve::Tree {
  std::vector<Segment> segments;
  AabbTree tree;
};

GuideCurve::GuideCurve(const Polyline& u) : closed_(u.closed), tree_(std::make_unique<Tree>()) {
  for (const Eigen::Vector3d& p : u.points)
    if (points_.empty() || (p.head<2>() - points_.back()).norm() > 0.0) points_.push_back(p.head<2>());
  const int num_segments = static_cast<int>(points_.size()) - 1;
  arc_.assign(points_.size(), 0.0);
  turn_.assign(num_segments, 0.0);
  for (int i = 0; i < num_segments; ++i) {
    direction_.push_back((points_[i + 1] - points_[i]).normalized());
    arc_[i + 1] = arc_[i] + (points_[i + 1] - points_[i]).norm();
    if (i > 0) turn_[i] = turn_[i - 1] + signed_angle(direction_[i - 1], direction_[i]);
    tree_->segments.emplace_back(Kernel::Point_3(points_[i].x(), points_[i].y(), 0.0),
                                 Kernel::Point_3(points_[i + 1].x(), points_[i + 1].y(), 0.0));
  }
  tree_->tree.insert(tree_->segments.begin(), tree_->segments.end());
  tree_->tree.build();
  Hint start{points_[0], 0};  // every query has a hint, so CGAL never builds its (lazy, locked) kd-tree
  p0_ = raw_foot(Eigen::Vector3d::Zero(), start);
}

GuideCurve::~GuideCurve() = default;
GuideCurve::GuideCurve(GuideCurve&&) noexcept = default;

GuideCurve::RawFoot GuideCurve::raw_foot(const Eigen::Vector3d& p, Hint& hint) const {
  const Eigen::Vector2d q = p.head<2>();
  const auto [closest, id] = tree_->tree.closest_point_and_primitive(
      Kernel::Point_3(q.x(), q.y(), 0.0),
      {Kernel::Point_3(hint.point.x(), hint.point.y(), 0.0), tree_->segments.begin() + hint.segment});
  const int k = static_cast<int>(id - tree_->segments.begin());
  hint = {Eigen::Vector2d(closest.x(), closest.y()), k};
  const int last = static_cast<int>(direction_.size()) - 1;
  const Eigen::Vector2d f(closest.x(), closest.y());
  const double along = (f - points_[k]).dot(direction_[k]);
  const double length = arc_[k + 1] - arc_[k];
  // The foot is a polyline vertex (not an open end) when it sits at a segment's end: P rotates there.
  const bool at_start = along <= 1e-12 * length && (k > 0 || closed_);
  const bool at_end = along >= (1.0 - 1e-12) * length && (k < last || closed_);
  Eigen::Vector2d normal = direction_[k];
  double s = arc_[k] + (q - points_[k]).dot(direction_[k]);  // beyond an open end, P keeps translating
  double theta = turn_[k];
  if (at_start || at_end) {
    const int vertex = at_start ? k : k + 1;
    const int before = at_start ? (k > 0 ? k - 1 : last) : k;
    const int after = at_start ? k : (k < last ? k + 1 : 0);
    const Eigen::Vector2d r = q - points_[vertex];
    const Eigen::Vector2d bisector = (direction_[before] + direction_[after]).normalized();
    normal = r.norm() > 1e-12 * length ? Eigen::Vector2d(left_of(r).normalized()) : bisector;
    if (normal.dot(bisector) < 0.0) normal = -normal;
    s = arc_[vertex];
    theta = turn_[before] + signed_angle(direction_[before], normal);
  }
  return {normal, s, theta, (q - f).dot(left_of(normal))};
}

std::vector<GuideFoot> GuideCurve::feet(const Vertices& points) const {
  std::vector<GuideFoot> out;
  out.reserve(points.rows());
  Hint hint{points_[0], 0};  // mesh vertices come in runs of neighbours: the last foot is a tight bound
  for (Eigen::Index v = 0; v < points.rows(); ++v) {
    const RawFoot f = raw_foot(points.row(v), hint);
    out.push_back({Eigen::Vector3d(f.normal.x(), f.normal.y(), 0.0), f.s - p0_.s, f.theta - p0_.theta, f.rho});
  }
  return out;
}

}  // namespace freecover::surface_detail
