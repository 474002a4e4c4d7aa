// The closed-form capsule-against-mesh distances the collision world uses for the part: a segment against one
// triangle, and the tree's bounded search over many.
#include "collision/triangle_tree.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

namespace freecover::detail {
namespace {

/// The point of triangle t nearest p (Ericson, Real-Time Collision Detection, 5.1.5): by Voronoi regions,
/// another method than the one under test.
Eigen::Vector3d nearest_on_triangle(const Eigen::Vector3d& p, const Triangle& t) {
  const Eigen::Vector3d &a = t[0], &b = t[1], &c = t[2];
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// The segment's distance to t by minimising the point distance along it: convex in the segment parameter,
/// so a ternary search finds it to 1e-12 of the parameter.
double reference_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Triangle& t) {
  const auto at = [&](double s) {
    const Eigen::Vector3d p = p0 + s * (p1 - p0);
    return (p - nearest_on_triangle(p, t)).norm();
  };
  double lo = 0.0, hi = 1.0;
  while (hi - lo > 1e-12) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (at(m1) < at(m2)) hi = m2;
    else lo = m1;
  }
  return std::min({at(0.0), at(1.0), at(0.5 * (lo + hi))});
}

/// The distance from p to the solid cylinder of radius r around the segment p0 - p1 (flat ends there), by its
/// axial and radial excess.
double point_cylinder_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double r) {
  const Eigen::Vector3d axis = (p1 - p0).normalized(), w = p - 0.5 * (p0 + p1);
  const double along = w.dot(axis);
  const double axial = std::max(0.0, std::abs(along) - 0.5 * (p1 - p0).norm());
  const double radial = std::max(0.0, (w - along * axis).norm() - r);
  return std::hypot(axial, radial);
}

/// The cylinder's distance to t by minimising the point distance over t: convex there, so nested ternary
/// searches over the barycentric coordinates (u, then v in [0, 1 - u]) find it. Another method than the one
/// under test (which takes the nearest points apart by the features they lie on).
double reference_cylinder_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double r, const Triangle& t) {
  const auto ternary = [](auto&& f, double lo, double hi) {
    while (hi - lo > 1e-10) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (f(m1) < f(m2)) hi = m2;
      else lo = m1;
    }
    return std::min({f(lo), f(hi), f(0.5 * (lo + hi))});
  };
  const auto over_v = [&](double u) {
    return ternary([&](double v) { return point_cylinder_distance(t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0]), p0, p1, r); },
                   0.0, 1.0 - u);
  };
  return ternary(over_v, 0.0, 1.0);
}

Eigen::Vector3d random_point(std::mt19937& rng, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  return {u(rng), u(rng), u(rng)};
}

TEST(TriangleTree, ASegmentsDistanceToATriangleMatchesTheVoronoiRegionReference) {
  std::mt19937 rng(3);
  const Triangle t{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.3, 0.8, 0)};
  int crossing = 0, inside_end = 0, edge = 0;
  for (int k = 0; k < 3000; ++k) {
    Triangle tri = t;
    if (k % 2) tri = {random_point(rng, 1), random_point(rng, 1), random_point(rng, 1)};  // any pose and shape
    Eigen::Vector3d p0 = random_point(rng, 1.5), p1 = random_point(rng, 1.5);
    if (k % 7 == 0) p1 = p0;                                        // a sphere's point
    if (k % 11 == 0) p1.z() = p0.z();                               // parallel to the fixed triangle's plane
    if (k % 13 == 0) p0 = 0.2 * tri[0] + 0.3 * tri[1] + 0.5 * tri[2] + Eigen::Vector3d(0, 0, 0.01);  // just over it
    const double d = segment_triangle_distance(p0, p1, tri), ref = reference_distance(p0, p1, tri);
    ASSERT_NEAR(d, ref, 1e-9) << k;
    if (ref < 1e-12) ++crossing;
    else if (std::abs(d - std::min((p0 - nearest_on_triangle(p0, tri)).norm(), (p1 - nearest_on_triangle(p1, tri)).norm())) < 1e-12) ++inside_end;
    else ++edge;
  }
  EXPECT_GT(crossing, 100);  // every way the nearest points can lie is exercised
  EXPECT_GT(inside_end, 100);
  EXPECT_GT(edge, 100);
}

TEST(TriangleTree, ADegenerateTriangleIsItsEdges) {
  const Triangle line{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)};
  EXPECT_NEAR(segment_triangle_distance({0.5, 1, 0}, {0.5, 1, 3}, line), 1.0, 1e-12);
  const Triangle point{Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1, 1)};
  EXPECT_NEAR(segment_triangle_distance({0, 0, 0}, {2, 0, 0}, point), std::sqrt(2.0), 1e-12);
}

/// A wavy sheet over the unit square, 2 n^2 triangles.
void wavy_sheet(int n, Vertices& v, Faces& f) {
  v.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      v.row(i * (n + 1) + j) << i / double(n), j / double(n), 0.05 * std::sin(9.0 * i / n) * std::cos(7.0 * j / n);
  f.resize(2 * n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      f.row(2 * (i * n + j)) << a, b, d;
      f.row(2 * (i * n + j) + 1) << a, d, c;
    }
}

// A wavy sheet of 2,000 triangles and segments of every length around it: the search below a bound is the
// least of the triangle distances, or the bound when none is nearer.
TEST(TriangleTree, TheSearchBelowABoundIsTheNearestTriangleOrTheBound) {
  const int n = 32;
  Vertices v;
  Faces f;
  wavy_sheet(n, v, f);
  const TriangleTree tree(v, f);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> len(0.0, 0.3), bound(0.005, 0.2);
  int found = 0, none = 0;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d p0 = Eigen::Vector3d(0.5, 0.5, 0) + random_point(rng, 0.6);
    const Eigen::Vector3d p1 = p0 + len(rng) * random_point(rng, 1).normalized();
    double nearest = std::numeric_limits<double>::infinity();
    for (Eigen::Index t = 0; t < f.rows(); ++t)
      nearest = std::min(nearest, segment_triangle_distance(p0, p1, {v.row(f(t, 0)).transpose(), v.row(f(t, 1)).transpose(),
                                                                      v.row(f(t, 2)).transpose()}));
    const double b = bound(rng);
    const double d = tree.segment_distance(p0, p1, b);
    if (nearest < b) {
      EXPECT_DOUBLE_EQ(d, nearest) << k;
      ++found;
    } else {
      EXPECT_EQ(d, b) << k;
      ++none;
    }
  }
  EXPECT_GT(found, 100);
  EXPECT_GT(none, 100);
  EXPECT_EQ(TriangleTree(Vertices(0, 3), Faces(0, 3)).segment_distance({0, 0, 0}, {1, 0, 0}, 0.3), 0.3);
}

// Cylinders of every proportion around triangles of every shape, farther than the radius from the axis: the
// closed form matches the reference, whether the nearest points are on the side or on an end (its face or rim).
TEST(TriangleTree, ACylindersDistanceToATriangleMatchesTheMinimumOverTheTriangle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> radius(0.01, 0.5);
  int side = 0, end = 0, touching = 0;
  for (int k = 0; k < 2000; ++k) {
    const Triangle tri{random_point(rng, 1), random_point(rng, 1), random_point(rng, 1)};
    const Eigen::Vector3d p0 = random_point(rng, 1.5), p1 = k % 5 == 0 ? p0 + 0.02 * random_point(rng, 1) : random_point(rng, 1.5);
    const double r = radius(rng);
    const double d = cylinder_triangle_distance(p0, p1, r, tri);
    if (segment_triangle_distance(p0, p1, tri) <= r) {
      EXPECT_TRUE(std::isnan(d)) << k;  // the capsule touches it: no answer
      ++touching;
      continue;
    }
    const double ref = reference_cylinder_distance(p0, p1, r, tri);
    ASSERT_NEAR(d, ref, 1e-8) << k;
    (std::abs(d - (segment_triangle_distance(p0, p1, tri) - r)) < 1e-9 ? side : end)++;  // the capsule's, or not
  }
  EXPECT_GT(side, 100);  // both ways the nearest points can lie are exercised
  EXPECT_GT(end, 100);
  EXPECT_GT(touching, 100);
}

// Searched below a bound, a segment's distance to a disk is the full search's where that is below the bound,
// else at least the bound (the search may stop early there).
TEST(TriangleTree, ASegmentsDistanceToADiskBelowABoundIsTheFullSearchsOrAtLeastTheBound) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> radius(0.01, 0.5), bound(0.0, 1.0);
  int nearer = 0, farther = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d a = random_point(rng, 1.5), b = random_point(rng, 1.5), centre = random_point(rng, 1);
    const Eigen::Vector3d axis = random_point(rng, 1).normalized();
    const double r = radius(rng), below = bound(rng);
    const double full = segment_disk_distance(a, b, centre, axis, r);
    const double searched = segment_disk_distance(a, b, centre, axis, r, below);
    if (full < below) {
      EXPECT_EQ(searched, full) << k;
      ++nearer;
    } else {
      EXPECT_GE(searched, below) << k;
      ++farther;
    }
  }
  EXPECT_GT(nearer, 100);
  EXPECT_GT(farther, 100);
}

// The tree's cylinder search below a bound is the least of the triangle distances, or the bound when none is
// nearer, or NaN where the capsule around the cylinder touches a triangle; `first` stops at any below the bound.
TEST(TriangleTree, TheCylinderSearchBelowABoundIsTheNearestTriangleOrTheBound) {
  Vertices v;
  Faces f;
  wavy_sheet(16, v, f);
  const TriangleTree tree(v, f);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> len(0.0, 0.3), bound(0.005, 0.2), radius(0.005, 0.05);
  int found = 0, none = 0, unknown = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p0 = Eigen::Vector3d(0.5, 0.5, 0) + random_point(rng, 0.6);
    const Eigen::Vector3d p1 = p0 + (0.001 + len(rng)) * random_point(rng, 1).normalized();
    const double r = radius(rng), b = bound(rng);
    double nearest = std::numeric_limits<double>::infinity();
    bool touches = false;
    for (Eigen::Index t = 0; t < f.rows(); ++t) {
      const Triangle tri{v.row(f(t, 0)).transpose(), v.row(f(t, 1)).transpose(), v.row(f(t, 2)).transpose()};
      const double d = cylinder_triangle_distance(p0, p1, r, tri);
      if (std::isnan(d)) touches = true;
      else nearest = std::min(nearest, d);
    }
    const double d = tree.cylinder_distance(p0, p1, r, b), any = tree.cylinder_distance(p0, p1, r, b, true);
    if (touches) {
      EXPECT_TRUE(std::isnan(d)) << k;
      ++unknown;
    } else if (nearest < b) {
      EXPECT_DOUBLE_EQ(d, nearest) << k;
      EXPECT_LT(any, b) << k;
      EXPECT_GE(any, nearest) << k;
      ++found;
    } else {
      EXPECT_EQ(d, b) << k;
      EXPECT_EQ(any, b) << k;
      ++none;
    }
  }
  EXPECT_GT(found, 50);
  EXPECT_GT(none, 50);
  EXPECT_GT(unknown, 20);
}

/// FCL's distance from a Shape(r, l) to the wavy sheet (GJK per triangle) at 300 random poses, against the tree's
/// closed form ours(tree, p0, p1, r) for the shape around the segment p0 - p1, where the shape is clear of the
/// sheet (FCL reports no depth): FCL's answer is never nearer, and farther by no more than its GJK's tolerance.
template <class Shape, class Ours>
void expect_fcl_within_its_tolerance(unsigned seed, double min_length, Ours&& ours) {
  Vertices v;
  Faces f;
  wavy_sheet(24, v, f);
  const TriangleTree tree(v, f);
  auto mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> points;
  for (Eigen::Index i = 0; i < v.rows(); ++i) points.push_back(v.row(i).transpose());
  std::vector<fcl::Triangle> triangles;
  for (Eigen::Index i = 0; i < f.rows(); ++i) triangles.emplace_back(f(i, 0), f(i, 1), f(i, 2));
  mesh->beginModel();
  mesh->addSubModel(points, triangles);
  mesh->endModel();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> radius(0.01, 0.08), length(min_length, 0.25), angle(-3.2, 3.2);
  int compared = 0;
  double worst = 0.0;  // m, FCL's distance over the tree's
  for (int k = 0; k < 300; ++k) {
    Eigen::Isometry3d pose = Eigen::Translation3d(Eigen::Vector3d(0.5, 0.5, 0.1) + random_point(rng, 0.4)) *
                             Eigen::AngleAxisd(angle(rng), random_point(rng, 1).normalized());
    const double r = radius(rng), l = length(rng);
    const Eigen::Vector3d half = 0.5 * l * pose.linear().col(2);
    const double d = ours(tree, pose.translation() - half, pose.translation() + half, r);
    if (!(d >= 1e-4)) continue;  // touching (or NaN: the cylinder's capsule touches): FCL's distance is no depth
    const Shape shape(r, l);
    fcl::DistanceRequestd request;
    fcl::DistanceResultd result;
    fcl::distance(mesh.get(), fcl::Transform3d::Identity(), &shape, pose, request, result);
    // FCL's GJK (libccd) stops within its tolerance above the distance: up to 13.5 um over it for capsules
    EXPECT_LE(d, result.min_distance + 1e-9) << k;
    worst = std::max(worst, result.min_distance - d);
    ++compared;
  }
  EXPECT_LT(worst, 2e-5);
  EXPECT_GT(compared, 150);
}

// What the collision world replaced: FCL's distance from a capsule to the mesh, against the tree's segment
// distance less the radius.
TEST(TriangleTree, ACapsulesDistanceToTheMeshIsFclsWithinItsTolerance) {
  expect_fcl_within_its_tolerance<fcl::Capsuled>(
      7, 0.0, [](const TriangleTree& tree, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double r) {
        return tree.segment_distance(p0, p1, 1.0) - r;
      });
}

// And for the tool: FCL's distance from a cylinder to the mesh, against the tree's cylinder distance.
TEST(TriangleTree, ACylindersDistanceToTheMeshIsFclsWithinItsTolerance) {
  expect_fcl_within_its_tolerance<fcl::Cylinderd>(
      17, 0.01, [](const TriangleTree& tree, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double r) {
        return tree.cylinder_distance(p0, p1, r, 1.0);
      });
}

}  // namespace
}  // namespace freecover::detail
