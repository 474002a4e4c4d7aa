#include "freecover/collision/collision_world.hpp"
#include "geometry/angle.hpp"

#include "collision/link_anchors.hpp"
#include "collision/triangle_tree.hpp"
#include "freecover/error.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace freecover {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using detail::kPi;
constexpr int kStatic = -1;  // anchor of the base frame (= world) and of the part and obstacles

enum class Role { Link, Tool, Part, Obstacle };

/// A mesh's bounding volume tree (OBBRSS, for distances).
std::shared_ptr<fcl::CollisionGeometryd> mesh_model(const CollisionShape& s) {
  auto mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> points(static_cast<std::size_t>(s.vertices.rows()));
  for (Eigen::Index i = 0; i < s.vertices.rows(); ++i) points[static_cast<std::size_t>(i)] = s.vertices.row(i).transpose();
  std::vector<fcl::Triangle> triangles(static_cast<std::size_t>(s.faces.rows()));
  for (Eigen::Index i = 0; i < s.faces.rows(); ++i)
    triangles[static_cast<std::size_t>(i)] = fcl::Triangle(s.faces(i, 0), s.faces(i, 1), s.faces(i, 2));
  mesh->beginModel();
  mesh->addSubModel(points, triangles);
  mesh->endModel();
  mesh->computeLocalAABB();
  return mesh;
}

std::shared_ptr<fcl::CollisionGeometryd> geometry_of(const CollisionShape& s) {
  switch (s.kind) {
    case CollisionShape::Kind::Box: return std::make_shared<fcl::Boxd>(s.box.x(), s.box.y(), s.box.z());
    case CollisionShape::Kind::Sphere: return std::make_shared<fcl::Sphered>(s.radius);
    case CollisionShape::Kind::Cylinder: return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
    case CollisionShape::Kind::Capsule: return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case CollisionShape::Kind::Mesh: break;
  }
  return mesh_model(s);
}

/// A bounding sphere of the shape in its own frame: centre and radius, m.
std::pair<Eigen::Vector3d, double> bounding_sphere(const CollisionShape& s) {
  switch (s.kind) {
    case CollisionShape::Kind::Box: return {Eigen::Vector3d::Zero(), 0.5 * s.box.norm()};
    case CollisionShape::Kind::Sphere: return {Eigen::Vector3d::Zero(), s.radius};
    case CollisionShape::Kind::Cylinder: return {Eigen::Vector3d::Zero(), std::hypot(s.radius, 0.5 * s.length)};
    case CollisionShape::Kind::Capsule: return {Eigen::Vector3d::Zero(), s.radius + 0.5 * s.length};
    case CollisionShape::Kind::Mesh: break;
  }
  const Eigen::Vector3d lo = s.vertices.colwise().minCoeff().transpose(), hi = s.vertices.colwise().maxCoeff().transpose();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  return {centre, (s.vertices.rowwise() - centre.transpose()).rowwise().norm().maxCoeff()};
}

/// A capsule around a shape: its segment runs along z of `frame` (shape frame) for +-half_length.
struct Swept {
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  double half_length = 0.0;
  double radius = 0.0;
  bool exact = false;     // the shape is this capsule (a capsule or a sphere)
  bool cylinder = false;  // the shape is this capsule with flat ends at +-half_length (a cylinder)
};

Swept swept_of(const CollisionShape& s) {
  Swept w;
  switch (s.kind) {
    case CollisionShape::Kind::Sphere: return {w.frame, 0.0, s.radius, true};
    case CollisionShape::Kind::Capsule: return {w.frame, 0.5 * s.length, s.radius, true};
    case CollisionShape::Kind::Cylinder: return {w.frame, 0.5 * s.length, s.radius, false, true};
    case CollisionShape::Kind::Box: {  // along the longest side, around the other two
      Eigen::Index k = 0;
      s.box.maxCoeff(&k);
      Eigen::Vector3d half = 0.5 * s.box;
      w.half_length = half[k];
      half[k] = 0.0;
      w.radius = half.norm();
      if (k != 2) w.frame.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Unit(k)).toRotationMatrix();
      return w;
    }
    case CollisionShape::Kind::Mesh: break;
  }
  const auto [centre, radius] = bounding_sphere(s);
  w.frame.translation() = centre;
  w.radius = radius;
  return w;
}

struct Body {
  std::string name;
  std::string owner;  // link, "tool", "part" or the obstacle's name
  Role role = Role::Link;
  int anchor = kStatic;  // index into RobotModel::joint_frames(q) (N = the tip), or kStatic
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // bounding sphere, body frame
  double radius = 0.0;
  Eigen::AlignedBox3d world_box;  // static bodies only
  Swept swept;                     // the capsule around it, body frame
  std::shared_ptr<detail::TriangleTree> triangles;  // a static mesh's, for capsules against it; else null
};

/// A body of the tool, the part or the cell (its own owner), before add() gives it its shape.
Body named_body(const std::string& name, Role role, int anchor = kStatic, const Eigen::Isometry3d& offset = Eigen::Isometry3d::Identity()) {
  Body b;
  b.name = b.owner = name;
  b.role = role;
  b.anchor = anchor;
  b.offset = offset;
  return b;
}

struct Pair {
  int a = 0, b = 0;
  double threshold = 0.0;  // m before the margin
  Eigen::VectorXd lever;   // per joint: how far a unit turn moves b's points relative to a, m/rad
};

double box_distance(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& p) {
  return (p - p.cwiseMax(box.min()).cwiseMin(box.max())).norm();
}

}  // namespace

struct CollisionWorld::Impl {
  explicit Impl(const RobotModel& arm) : robot(arm) {}

  RobotModel robot;
  std::vector<Body> bodies;
  std::vector<Pair> pairs;
  Eigen::VectorXd lever;  // per joint: bound on the distance from its axis to any moving body point, m
  double extra_margin = 0.0;  // CollisionOptions::margin
  std::vector<std::pair<std::string, std::string>> touching;  // self pairs dropped as always in contact

  std::vector<Eigen::Isometry3d> poses(const Eigen::VectorXd& q) const {
    const std::vector<Eigen::Isometry3d> frames = robot.joint_frames(q);
    std::vector<Eigen::Isometry3d> out(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i)
      out[i] = (bodies[i].anchor == kStatic ? Eigen::Isometry3d::Identity() : frames[static_cast<std::size_t>(bodies[i].anchor)]) *
               bodies[i].offset;
    return out;
  }

  /// Lower bound on the distance between the pair's bodies from their bounding volumes, m.
  double bound_distance(const Pair& p, const std::vector<Eigen::Isometry3d>& pose) const {
    const Body& a = bodies[static_cast<std::size_t>(p.a)];
    const Body& b = bodies[static_cast<std::size_t>(p.b)];
    const Eigen::Vector3d ca = pose[static_cast<std::size_t>(p.a)] * a.centre;
    if (b.anchor == kStatic) return box_distance(b.world_box, ca) - a.radius;
    return (ca - pose[static_cast<std::size_t>(p.b)] * b.centre).norm() - a.radius - b.radius;
  }

  /// Distance of the pair, searched only below `bound` (returns >= bound when nothing is nearer), m.
  double distance(const Pair& p, const std::vector<Eigen::Isometry3d>& pose, double bound) const {
    if (bound <= 0) return collides(p, pose) ? -penetration(p, pose) : bound;
    const Body& a = bodies[static_cast<std::size_t>(p.a)];
    const Body& b = bodies[static_cast<std::size_t>(p.b)];
    if (b.triangles && (a.swept.exact || a.swept.cylinder)) {  // against a static mesh: closed form
      const double d = mesh_gap(p, pose, bound);
      if (d > 0) return d;
      if (a.swept.exact) return -penetration(p, pose);  // a cylinder whose capsule touches the mesh: FCL's
    }
    if (!b.triangles && a.swept.exact && b.swept.exact) {  // two capsules: closed form
      const double d = capsule_gap(p, pose);
      return d > 0 ? std::min(d, bound) : -penetration(p, pose);
    }
    return fcl_distance(p, pose, bound);
  }

  /// FCL's distance of the pair searched below `bound` (>= bound when nothing is nearer), its depth where they touch, m.
  double fcl_distance(const Pair& p, const std::vector<Eigen::Isometry3d>& pose, double bound) const {
    fcl::DistanceRequestd request;
    fcl::DistanceResultd result;
    result.min_distance = bound;  // FCL prunes every bounding volume farther than the current minimum
    fcl::distance(bodies[static_cast<std::size_t>(p.a)].geometry.get(), pose[static_cast<std::size_t>(p.a)],
                  bodies[static_cast<std::size_t>(p.b)].geometry.get(), pose[static_cast<std::size_t>(p.b)], request, result);
    if (result.min_distance > 0) return result.min_distance;
    return -penetration(p, pose);
  }

  /// The pair's distance (m) where it is nearer than `threshold`, else a value >= threshold: what within()
  /// and then distance() answer, in one search (within's cheap tests first, then the search that gives the
  /// distance, not one that only finds some triangle nearer than the threshold).
  double distance_below(const Pair& p, const std::vector<Eigen::Isometry3d>& pose, double threshold) const {
    if (bound_distance(p, pose) >= threshold) return threshold;
    if (threshold <= 0) return within(p, pose, threshold) ? distance(p, pose, threshold) : threshold;  // touching: FCL
    const Body& a = bodies[static_cast<std::size_t>(p.a)];
    const Body& b = bodies[static_cast<std::size_t>(p.b)];
    if (b.triangles) {
      const bool closed = a.swept.exact || a.swept.cylinder;  // else the capsule around it gives a lower bound
      const double gap = mesh_gap(p, pose, threshold, !closed);
      if (gap >= threshold) return threshold;
      if (closed && gap > 0) return gap;
      if (a.swept.exact) return -penetration(p, pose);  // NaN (a cylinder whose capsule touches): FCL decides
    } else if (b.anchor != kStatic || b.swept.exact) {
      const double gap = capsule_gap(p, pose);
      if (gap >= threshold) return threshold;
      if (a.swept.exact && b.swept.exact) return gap > 0 ? gap : -penetration(p, pose);
    } else if (!grown_touches(a.swept, pose[static_cast<std::size_t>(p.a)] * a.swept.frame, b,
                              pose[static_cast<std::size_t>(p.b)], threshold)) {
      return threshold;
    }
    return fcl_distance(p, pose, threshold);
  }

  /// Is the pair nearer than `threshold` (m)? Exact. The capsules around the bodies answer most pairs in
  /// closed form (against another capsule, or against a static mesh by its triangle tree: a capsule grown by
  /// the threshold is again a capsule; a cylinder against the mesh too), so FCL's searches, the costly part,
  /// only run for a box or mesh within reach of the other body, and a cylinder against another moving body.
  bool within(const Pair& p, const std::vector<Eigen::Isometry3d>& pose, double threshold) const {
    if (bound_distance(p, pose) >= threshold) return false;
    const Body& a = bodies[static_cast<std::size_t>(p.a)];
    const Body& b = bodies[static_cast<std::size_t>(p.b)];
    if (b.triangles) {
      const double gap = mesh_gap(p, pose, threshold, true);
      if (gap >= threshold) return false;
      if (a.swept.exact || (a.swept.cylinder && gap > 0)) return true;  // NaN: a cylinder FCL decides
    } else if (b.anchor != kStatic || b.swept.exact) {  // a moving body, or a static capsule (a link on the base)
      if (capsule_gap(p, pose) >= threshold) return false;
      if (a.swept.exact && b.swept.exact) return true;
    } else {
      const Eigen::Isometry3d sa = pose[static_cast<std::size_t>(p.a)] * a.swept.frame;
      if (!grown_touches(a.swept, sa, b, pose[static_cast<std::size_t>(p.b)], threshold)) return false;
      if (a.swept.exact) return true;
    }
    return distance(p, pose, threshold) < threshold;
  }

  /// The distance from the capsule around the moving body to the static mesh (m), searched below `bound`
  /// (>= bound when nothing is nearer; with `first`, any distance below it where there is one): exact for a
  /// capsule or sphere, and for a cylinder (the cylinder's own, NaN where its capsule touches the mesh), else
  /// a lower bound.
  double mesh_gap(const Pair& p, const std::vector<Eigen::Isometry3d>& pose, double bound, bool first = false) const {
    const Body& a = bodies[static_cast<std::size_t>(p.a)];
    const Body& b = bodies[static_cast<std::size_t>(p.b)];
    const Eigen::Isometry3d sa = pose[static_cast<std::size_t>(p.b)].inverse() * pose[static_cast<std::size_t>(p.a)] * a.swept.frame;
    const Eigen::Vector3d za = a.swept.half_length * sa.linear().col(2);
    const Eigen::Vector3d p0 = sa.translation() - za, p1 = sa.translation() + za;
    if (a.swept.cylinder) return b.triangles->cylinder_distance(p0, p1, a.swept.radius, bound, first);
    const double grown = bound + a.swept.radius;
    const double d = b.triangles->segment_distance(p0, p1, grown, first);
    return d >= grown ? bound : d - a.swept.radius;  // (bound + r) - r may round below bound
  }

  /// The distance between the capsules around two moving bodies (m): exact for two capsules, else a lower bound.
  double capsule_gap(const Pair& p, const std::vector<Eigen::Isometry3d>& pose) const {
    const Swept& wa = bodies[static_cast<std::size_t>(p.a)].swept;
    const Swept& wb = bodies[static_cast<std::size_t>(p.b)].swept;
    const Eigen::Isometry3d sa = pose[static_cast<std::size_t>(p.a)] * wa.frame, sb = pose[static_cast<std::size_t>(p.b)] * wb.frame;
    const Eigen::Vector3d za = wa.half_length * sa.linear().col(2), zb = wb.half_length * sb.linear().col(2);
    double s = 0.0, t = 0.0;
    Eigen::Vector3d ca, cb;
    const double between = std::sqrt(fcl::detail::closestPtSegmentSegment<double>(
        sa.translation() - za, sa.translation() + za, sb.translation() - zb, sb.translation() + zb, &s, &t, &ca, &cb));
    return between - wa.radius - wb.radius;
  }

  /// Does the capsule `swept` at `at`, grown by `grow` (m), touch the static body `b` (a box, sphere or cylinder)?
  static bool grown_touches(const Swept& swept, const Eigen::Isometry3d& at, const Body& b, const Eigen::Isometry3d& b_pose,
                            double grow) {
    const double r = swept.radius + grow;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    const fcl::CollisionGeometryd* other = b.geometry.get();
    if (swept.half_length > 0) {
      const fcl::Capsuled grown(r, 2 * swept.half_length);
      fcl::collide(other, b_pose, &grown, at, request, result);
    } else {
      const fcl::Sphered grown(r);
      fcl::collide(other, b_pose, &grown, at, request, result);
    }
    return result.isCollision();
  }

  bool collides(const Pair& p, const std::vector<Eigen::Isometry3d>& pose) const {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(bodies[static_cast<std::size_t>(p.a)].geometry.get(), pose[static_cast<std::size_t>(p.a)],
                 bodies[static_cast<std::size_t>(p.b)].geometry.get(), pose[static_cast<std::size_t>(p.b)], request, result);
    return result.isCollision();
  }

  double penetration(const Pair& p, const std::vector<Eigen::Isometry3d>& pose) const {
    fcl::CollisionRequestd request(16, true);
    fcl::CollisionResultd result;
    fcl::collide(bodies[static_cast<std::size_t>(p.a)].geometry.get(), pose[static_cast<std::size_t>(p.a)],
                 bodies[static_cast<std::size_t>(p.b)].geometry.get(), pose[static_cast<std::size_t>(p.b)], request, result);
    double depth = 0.0;
    for (std::size_t i = 0; i < result.numContacts(); ++i) depth = std::max(depth, result.getContact(i).penetration_depth);
    return depth;
  }

  /// The pair with the least distance - (threshold + margin_of(pair)) among those below their threshold.
  template <class Margin>
  CollisionCheck worst(const Eigen::VectorXd& q, Margin&& margin_of) const {
    return worst_of(nearer(poses(q), all_pairs(), margin_of));
  }

  /// A pair nearer than its threshold: its index into pairs, its distance and its threshold, m.
  struct Near {
    int pair = 0;
    double distance = 0.0, threshold = 0.0;
  };

  /// The pairs of `among` (indices into pairs) nearer than their threshold + margin_of(pair) at the body
  /// poses `pose`, in that order, each with its distance.
  template <class Margin>
  std::vector<Near> nearer(const std::vector<Eigen::Isometry3d>& pose, const std::vector<int>& among, Margin&& margin_of) const {
    std::vector<Near> out;
    for (const int i : among) {
      const Pair& p = pairs[static_cast<std::size_t>(i)];
      const double threshold = p.threshold + margin_of(p);
      const double d = distance_below(p, pose, threshold);
      if (d < threshold) out.push_back({i, d, threshold});
    }
    return out;
  }

  /// The report of the pair with the least distance - threshold in `near` (the first of equals; not colliding
  /// when `near` is empty).
  CollisionCheck worst_of(const std::vector<Near>& near) const {
    CollisionCheck result;
    double worst_excess = kInf;
    for (const Near& n : near) {
      if (n.distance - n.threshold >= worst_excess) continue;
      worst_excess = n.distance - n.threshold;
      result = report(pairs[static_cast<std::size_t>(n.pair)], n.distance, n.threshold);
    }
    return result;
  }

  std::vector<int> all_pairs() const {
    std::vector<int> out(pairs.size());
    for (std::size_t i = 0; i < pairs.size(); ++i) out[i] = static_cast<int>(i);
    return out;
  }

  CollisionCheck report(const Pair& p, double d, double threshold) const {
    CollisionCheck c;
    c.colliding = d < threshold;
    c.body_a = bodies[static_cast<std::size_t>(p.a)].name;
    c.body_b = bodies[static_cast<std::size_t>(p.b)].name;
    c.distance = d;
    c.threshold = threshold;
    return c;
  }

  void add(Body body, const CollisionShape& shape) {
    body.geometry = geometry_of(shape);
    std::tie(body.centre, body.radius) = bounding_sphere(shape);
    body.swept = swept_of(shape);
    if (body.anchor == kStatic && shape.kind == CollisionShape::Kind::Mesh)
      body.triangles = std::make_shared<detail::TriangleTree>(shape.vertices, shape.faces);
    if (body.anchor == kStatic) {
      const fcl::AABBd& local = body.geometry->aabb_local;
      body.world_box = Eigen::AlignedBox3d();
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d p((corner & 1) ? local.max_.x() : local.min_.x(), (corner & 2) ? local.max_.y() : local.min_.y(),
                                (corner & 4) ? local.max_.z() : local.min_.z());
        body.world_box.extend(body.offset * p);
      }
    }
    bodies.push_back(std::move(body));
  }
};

namespace {

/// The arm's bodies: the builtin Panda's capsules, or the URDF's <collision> elements.
void add_arm(CollisionWorld::Impl& w, const CollisionOptions& options) {
  const auto anchors = detail::link_anchors(w.robot);
  auto bodies = builtin_collision_bodies(w.robot);
  if (bodies.empty()) bodies = urdf_collision_bodies(w.robot, options.urdf_dir, options.package_dirs);
  for (auto& [link, body] : bodies) {
    const auto it = anchors.find(link);
    if (it == anchors.end()) continue;  // moves with a joint outside the chain
    Body b;
    b.name = body.name;
    b.owner = link;
    b.anchor = it->second.anchor;
    b.offset = it->second.offset * body.pose;
    w.add(std::move(b), body.shape);
  }
}

bool allowed(const std::vector<std::pair<std::string, std::string>>& pairs, const Body& a, const Body& b) {
  for (const auto& [x, y] : pairs) {
    const bool ax = x == a.name || x == a.owner, ay = y == a.name || y == a.owner;
    const bool bx = x == b.name || x == b.owner, by = y == b.name || y == b.owner;
    if ((ax && by) || (ay && bx)) return true;
  }
  return false;
}

/// The rigid group along the chain: the base is -1, joint i's link i; the tip rides on the last link.
int group_of(const Body& b, int dof) { return b.anchor == kStatic ? -1 : std::min(b.anchor, dof - 1); }

/// A body moved by joint 1 only that touches a static body at every angle of joint 1 is the arm's mount
/// (a table or stand under the base): no motion can change that contact, so the pair is not checked.
bool is_mount(const CollisionWorld::Impl& w, const Pair& p) {
  const Body& moving = w.bodies[static_cast<std::size_t>(p.a)];
  if (group_of(moving, w.robot.dof()) != 0 || w.bodies[static_cast<std::size_t>(p.b)].anchor != kStatic) return false;
  const JointLimits& lim = w.robot.limits();
  const double lo = std::isfinite(lim.lower[0]) ? lim.lower[0] : -kPi, hi = std::isfinite(lim.upper[0]) ? lim.upper[0] : kPi;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(w.robot.dof());
  for (int i = 0; i < w.robot.dof(); ++i)
    if (std::isfinite(lim.lower[i]) && std::isfinite(lim.upper[i])) q[i] = 0.5 * (lim.lower[i] + lim.upper[i]);
  constexpr int kSamples = 36;
  for (int k = 0; k <= kSamples; ++k) {
    q[0] = lo + (hi - lo) * k / kSamples;
    if (!w.collides(p, w.poses(q))) return false;
  }
  return true;
}

/// Point k >= 1 of the Halton sequence in `base`, in [0, 1): samples spread without a seed.
double halton(int k, int base) {
  double f = 1.0, r = 0.0;
  for (; k > 0; k /= base) {
    f /= base;
    r += f * (k % base);
  }
  return r;
}

/// Configuration k of a deterministic spread over the joint ranges (a joint without limits: one turn).
Eigen::VectorXd spread_configuration(const RobotModel& robot, int k) {
  constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};
  const JointLimits& lim = robot.limits();
  Eigen::VectorXd q(robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    const bool bounded = std::isfinite(lim.lower[i]) && std::isfinite(lim.upper[i]);
    const double lo = bounded ? lim.lower[i] : -kPi, hi = bounded ? lim.upper[i] : kPi;
    q[i] = lo + (hi - lo) * halton(k, kPrimes[i % 16]);  // an arm of more than 16 joints repeats a base
  }
  return q;
}

/// Drops the self pairs in collision at (almost) every configuration: shapes that overlap across the joints
/// between them (a wrist's stacked cylinders in a third-party URDF), which no motion can separate. MoveIt's
/// setup assistant finds them the same way: it samples random configurations and disables the pairs in
/// collision in at least 95 % of them. Only pairs colliding at the first sample are followed.
void drop_always_touching(CollisionWorld::Impl& w) {
  constexpr int kSamples = 400;
  constexpr double kAlwaysFraction = 0.95;  // MoveIt setup assistant's default min_collision_fraction
  constexpr int kMisses = static_cast<int>((1.0 - kAlwaysFraction) * kSamples);
  std::vector<std::size_t> candidates;
  std::vector<Eigen::Isometry3d> pose = w.poses(spread_configuration(w.robot, 1));
  for (std::size_t i = 0; i < w.pairs.size(); ++i) {
    const Pair& p = w.pairs[i];
    if (w.bodies[static_cast<std::size_t>(p.b)].anchor != kStatic && w.collides(p, pose)) candidates.push_back(i);
  }
  std::vector<int> misses(candidates.size(), 0);
  for (int k = 2; k <= kSamples && !candidates.empty(); ++k) {
    pose = w.poses(spread_configuration(w.robot, k));
    for (std::size_t c = 0; c < candidates.size(); ++c)
      if (misses[c] <= kMisses && !w.collides(w.pairs[candidates[c]], pose)) ++misses[c];
  }
  std::vector<bool> drop(w.pairs.size(), false);
  for (std::size_t c = 0; c < candidates.size(); ++c)
    if (misses[c] <= kMisses) drop[candidates[c]] = true;
  std::vector<Pair> kept;
  for (std::size_t i = 0; i < w.pairs.size(); ++i) {
    if (!drop[i]) kept.push_back(w.pairs[i]);
    else w.touching.emplace_back(w.bodies[static_cast<std::size_t>(w.pairs[i].a)].name, w.bodies[static_cast<std::size_t>(w.pairs[i].b)].name);
  }
  w.pairs = std::move(kept);
}

void add_pairs(CollisionWorld::Impl& w, const CollisionOptions& options) {
  std::vector<std::pair<std::string, std::string>> allowed_pairs = builtin_allowed_pairs(w.robot);
  allowed_pairs.insert(allowed_pairs.end(), options.allowed_pairs.begin(), options.allowed_pairs.end());
  const int n = static_cast<int>(w.bodies.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Body& a = w.bodies[static_cast<std::size_t>(i)];
      const Body& b = w.bodies[static_cast<std::size_t>(j)];
      if (a.anchor == kStatic && b.anchor == kStatic) continue;
      if (allowed(allowed_pairs, a, b)) continue;
      const bool robot_a = a.role == Role::Link || a.role == Role::Tool, robot_b = b.role == Role::Link || b.role == Role::Tool;
      if (robot_a && robot_b) {
        if (!options.self || std::abs(group_of(a, w.robot.dof()) - group_of(b, w.robot.dof())) < 2) continue;
      }
      Pair p;  // the static body second
      p.a = a.anchor == kStatic ? j : i;
      p.b = a.anchor == kStatic ? i : j;
      const bool tool_part = (a.role == Role::Tool && b.role == Role::Part) || (a.role == Role::Part && b.role == Role::Tool);
      if (tool_part) p.threshold = options.clearance;
      if (is_mount(w, p)) continue;
      w.pairs.push_back(p);
    }
  // The builtin Panda's list is MoveIt's, found by the same sampling; a URDF arm gets its own.
  if (options.self && builtin_allowed_pairs(w.robot).empty()) drop_always_touching(w);
}

/// Per joint i, a bound R_i on the distance from its axis to any point of `body` when the joint moves it
/// (0 otherwise): the lengths between the consecutive joint frames i..k of the body's anchor k (constant
/// for revolute joints) plus the body's farthest point from frame k. A step dq then moves no point of the
/// body farther than sum_i |dq_i| R_i.
Eigen::VectorXd body_levers(const CollisionWorld::Impl& w, const Body& body, const std::vector<double>& along) {
  const int n = w.robot.dof();
  Eigen::VectorXd lever = Eigen::VectorXd::Zero(n);
  if (body.anchor == kStatic) return lever;
  const double extent = (body.offset * body.centre).norm() + body.radius;
  for (int i = 0; i <= std::min(body.anchor, n - 1); ++i)
    lever[i] = along[static_cast<std::size_t>(body.anchor)] - along[static_cast<std::size_t>(i)] + extent;
  return lever;
}

/// Path length from joint frame 0 to each joint frame k (k = N: the tip), at mid-range (constant for revolute joints).
std::vector<double> frame_path_lengths(const RobotModel& robot) {
  const int n = robot.dof();
  const JointLimits& lim = robot.limits();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i)
    if (std::isfinite(lim.lower[i]) && std::isfinite(lim.upper[i])) q[i] = 0.5 * (lim.lower[i] + lim.upper[i]);
  const std::vector<Eigen::Isometry3d> frames = robot.joint_frames(q);
  std::vector<double> along(static_cast<std::size_t>(n) + 1, 0.0);
  for (int k = 1; k <= n; ++k)
    along[static_cast<std::size_t>(k)] = along[static_cast<std::size_t>(k - 1)] +
        (frames[static_cast<std::size_t>(k)].translation() - frames[static_cast<std::size_t>(k - 1)].translation()).norm();
  return along;
}

/// The whole-world levers, and each pair's: only joints between the two bodies move one relative to the other.
void add_levers(CollisionWorld::Impl& w) {
  const std::vector<double> along = frame_path_lengths(w.robot);
  std::vector<Eigen::VectorXd> per_body;
  w.lever = Eigen::VectorXd::Zero(w.robot.dof());
  for (const Body& b : w.bodies) {
    per_body.push_back(body_levers(w, b, along));
    w.lever = w.lever.cwiseMax(per_body.back());
  }
  for (Pair& p : w.pairs) {
    // the body farther along the chain moves relative to the other only by the joints after the other's anchor
    const Body& a = w.bodies[static_cast<std::size_t>(p.a)];
    const Body& b = w.bodies[static_cast<std::size_t>(p.b)];
    const bool a_outer = a.anchor >= b.anchor;
    const Body& inner = a_outer ? b : a;
    p.lever = per_body[static_cast<std::size_t>(a_outer ? p.a : p.b)];
    for (int i = 0; i <= std::min(inner.anchor, w.robot.dof() - 1); ++i) p.lever[i] = 0.0;
  }
}

}  // namespace

CollisionWorld::CollisionWorld(const RobotModel& robot, const Vertices& part_vertices, const Faces& part_faces,
                               const CollisionOptions& options)
    : impl_(std::make_unique<Impl>(robot)) {
  if (!(std::isfinite(options.clearance) && options.clearance >= 0))
    throw InvalidInputError("collision.clearance must be >= 0 m, got " + std::to_string(options.clearance));
  if (!(std::isfinite(options.margin) && options.margin >= 0))
    throw InvalidInputError("collision.margin must be >= 0 m, got " + std::to_string(options.margin));
  Impl& w = *impl_;
  add_arm(w, options);
  if (options.tool_body) {
    w.add(named_body("tool", Role::Tool, robot.dof(), options.tool_body->pose), options.tool_body->shape);
  }
  if (part_faces.rows() > 0) {
    CollisionShape part;
    part.kind = CollisionShape::Kind::Mesh;
    part.vertices = part_vertices;
    part.faces = part_faces;
    w.add(named_body("part", Role::Part), part);
  }
  std::set<std::string> names;
  for (const Body& b : w.bodies) names.insert(b.name);
  for (const CollisionBody& o : options.obstacles) {
    if (o.name.empty() || !names.insert(o.name).second)
      throw InvalidInputError("cell.obstacles: obstacle name '" + o.name + "' is empty or used twice (names must be unique)");
    w.add(named_body(o.name, Role::Obstacle, kStatic, o.pose), o.shape);
  }
  for (const auto& [x, y] : options.allowed_pairs) {
    for (const std::string& name : {x, y}) {
      const bool known = std::any_of(w.bodies.begin(), w.bodies.end(), [&](const Body& b) { return b.name == name || b.owner == name; });
      if (!known) throw InvalidInputError("collision.allowed_pairs: no body or link named '" + name + "'");
    }
  }
  add_pairs(w, options);
  add_levers(w);
  w.extra_margin = options.margin;
}

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

CollisionCheck CollisionWorld::check(const Eigen::VectorXd& q, double margin) const {
  return impl_->worst(q, [margin](const Pair&) { return margin; });
}

namespace {

/// check_motion's margin of a pair (m): half of what `motion` (rad, per joint) can move one body relative to the
/// other, plus `extra`.
auto motion_margin(const Eigen::VectorXd& motion, int dof, double extra) {
  if (motion.size() != dof) throw InvalidInputError("collision motion bound must have " + std::to_string(dof) + " entries");
  return [step = Eigen::VectorXd(motion.cwiseAbs()), extra](const Pair& p) { return extra + 0.5 * p.lever.dot(step); };
}

}  // namespace

CollisionCheck CollisionWorld::check_motion(const Eigen::VectorXd& q, const Eigen::VectorXd& motion, double slack) const {
  return impl_->worst(q, motion_margin(motion, impl_->robot.dof(), impl_->extra_margin + slack));
}

bool CollisionWorld::collides_motion(const Eigen::VectorXd& q, const Eigen::VectorXd& motion, double slack) const {
  const Impl& w = *impl_;
  const auto margin_of = motion_margin(motion, w.robot.dof(), w.extra_margin + slack);
  const std::vector<Eigen::Isometry3d> pose = w.poses(q);
  return std::any_of(w.pairs.begin(), w.pairs.end(), [&](const Pair& p) { return w.within(p, pose, p.threshold + margin_of(p)); });
}

CollisionCheck CollisionWorld::check_segment(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                             const Eigen::VectorXd& deviation, double slack) const {
  const Impl& w = *impl_;
  if (a.size() != w.robot.dof() || b.size() != a.size() || deviation.size() != a.size())
    throw InvalidInputError("check_segment: a, b and the deviation must have " + std::to_string(w.robot.dof()) +
                            " entries");
  // A point of the piece is at most half of it from the midpoint: check_motion's margin for |to - from| covers
  // that, and for 2 * deviation the step off it. Where a pair fails, its distance at the midpoint clears the
  // part of the piece around it that its motion cannot close (conservative advancement), and only the rest
  // is looked at again, for the pairs that failed.
  const Eigen::VectorXd off = deviation.cwiseAbs();
  struct Piece {
    Eigen::VectorXd from, to;
    std::vector<int> pairs;
  };
  std::vector<Piece> open{{a, b, w.all_pairs()}};
  while (!open.empty()) {
    Piece piece = std::move(open.back());
    open.pop_back();
    const Eigen::VectorXd mid = 0.5 * (piece.from + piece.to), span = (piece.to - piece.from).cwiseAbs();
    const auto margin_of = [&](const Pair& p) { return w.extra_margin + slack + p.lever.dot(0.5 * span + off); };
    const std::vector<Eigen::Isometry3d> pose = w.poses(mid);
    const std::vector<Impl::Near> near = w.nearer(pose, piece.pairs, margin_of);
    if (near.empty()) continue;
    if (0.5 * sweep_bound(piece.from, piece.to) <= segment_resolution()) return w.worst_of(near);
    double clear = 0.5;  // of the piece, each side of the midpoint, that every failed pair keeps clear
    std::vector<int> failed;
    for (const Impl::Near& n : near) {
      const Pair& p = w.pairs[static_cast<std::size_t>(n.pair)];
      const double spare = n.distance - p.threshold - w.extra_margin - slack - p.lever.dot(off);
      const double per_piece = p.lever.dot(span);
      clear = std::min(clear, per_piece > 0 ? std::max(0.0, spare) / per_piece : 0.5);
      failed.push_back(n.pair);
    }
    open.push_back({mid + clear * (piece.to - piece.from), piece.to, failed});
    open.push_back({piece.from, mid - clear * (piece.to - piece.from), std::move(failed)});
  }
  return {};
}

CollisionCheck CollisionWorld::closest(const Eigen::VectorXd& q) const {
  const Impl& w = *impl_;
  const std::vector<Eigen::Isometry3d> pose = w.poses(q);
  CollisionCheck best;
  double best_excess = kInf;
  for (const Pair& p : w.pairs) {
    const double d = w.distance(p, pose, std::numeric_limits<double>::max());
    if (d - p.threshold >= best_excess) continue;
    best_excess = d - p.threshold;
    best = w.report(p, d, p.threshold);
  }
  return best;
}

double CollisionWorld::sweep_bound(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  return (b - a).cwiseAbs().dot(impl_->lever);
}

double CollisionWorld::stride_margin(double joint_step) const {
  double worst = 0.0;
  for (const Pair& p : impl_->pairs) worst = std::max(worst, 0.5 * joint_step * p.lever.sum());
  return impl_->extra_margin + worst;
}

std::vector<std::pair<std::string, std::string>> CollisionWorld::touching_pairs() const { return impl_->touching; }

std::vector<std::string> CollisionWorld::body_names() const {
  std::vector<std::string> names;
  for (const Body& b : impl_->bodies) names.push_back(b.name);
  return names;
}

std::vector<std::pair<std::string, std::string>> CollisionWorld::checked_pairs() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Pair& p : impl_->pairs)
    out.emplace_back(impl_->bodies[static_cast<std::size_t>(p.a)].name, impl_->bodies[static_cast<std::size_t>(p.b)].name);
  return out;
}

const std::string& CollisionWorld::owner_of(const std::string& body) const {
  for (const Body& b : impl_->bodies)
    if (b.name == body) return b.owner;
  throw InvalidInputError("no collision body named '" + body + "'");
}

}  // namespace freecover
