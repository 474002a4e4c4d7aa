// MeshIndex: ray casts and closest points against analytic answers and against CGAL's own AABB-tree
// queries, barycentric round trips, input errors, and concurrent queries.
#include "geometry/test_meshes.hpp"

#include <freecover/error.hpp>
#include <freecover/geometry/mesh_index.hpp>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <gtest/gtest.h>

#include <random>
#include <thread>
#include <vector>

namespace freecover {
namespace {

using test::icosphere;
using test::unit_cube;

MeshIndex index_of(const test::TestMesh& m) { return MeshIndex(m.vertices, m.faces); }

Eigen::Vector3d reconstruct(const MeshIndex& index, const SurfacePoint& s) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) p += s.barycentric[c] * index.vertices().row(index.faces()(s.face, c)).transpose();
  return p;
}

/// Checks the invariants of any SurfacePoint: weights in the face summing to 1 that give the point.
void expect_consistent(const MeshIndex& index, const SurfacePoint& s) {
  ASSERT_GE(s.face, 0);
  ASSERT_LT(s.face, index.num_faces());
  EXPECT_NEAR(s.barycentric.sum(), 1.0, 1e-12);
  EXPECT_GE(s.barycentric.minCoeff(), -1e-9);
  EXPECT_LT((reconstruct(index, s) - s.point).norm(), 1e-12);
}

/// Random unit vectors, seeded.
std::vector<Eigen::Vector3d> random_directions(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  return out;
}

TEST(MeshIndex, CubeSizeAreaAndNormals) {
  const MeshIndex cube = index_of(unit_cube());
  EXPECT_EQ(cube.num_faces(), 12);
  EXPECT_DOUBLE_EQ(cube.area(), 6.0);
  EXPECT_TRUE(cube.face_normal(0).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(cube.face_normal(11).isApprox(Eigen::Vector3d(1, 0, 0)));
}

TEST(MeshIndex, RejectsBadMeshAndBadQueries) {
  auto bad = unit_cube();
  bad.faces(4, 1) = 8;
  EXPECT_THROW(index_of(bad), MeshError);
  const MeshIndex cube = index_of(unit_cube());
  EXPECT_THROW(cube.first_hit({0, 0, 0}, {0, 0, 0}), InvalidInputError);
  EXPECT_THROW(cube.first_hit({0, 0, NAN}, {0, 0, 1}), InvalidInputError);
  EXPECT_THROW(cube.first_hit({0, 0, 0}, {0, 0, 1}, -1.0), InvalidInputError);
  EXPECT_THROW(cube.closest_point({INFINITY, 0, 0}), InvalidInputError);
  EXPECT_THROW(cube.face_normal(12), InvalidInputError);
  EXPECT_THROW(cube.barycentric(-1, {0, 0, 0}), InvalidInputError);
}

TEST(MeshIndex, RayHitsCubeFaceAtAnalyticDistance) {
  const MeshIndex cube = index_of(unit_cube());
  const auto hit = cube.first_hit({0.3, 0.6, -2.0}, {0, 0, 5});  // direction need not be unit
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 2.0, 1e-15);
  EXPECT_TRUE(hit->point.isApprox(Eigen::Vector3d(0.3, 0.6, 0.0), 1e-15));
  EXPECT_LT(hit->face, 2);  // one of the two z = 0 faces
  expect_consistent(cube, *hit);

  const auto inside = cube.first_hit({0.5, 0.25, 0.5}, {1, 0, 0});
  ASSERT_TRUE(inside);
  EXPECT_NEAR(inside->distance, 0.5, 1e-15);
  EXPECT_TRUE(cube.face_normal(inside->face).isApprox(Eigen::Vector3d(1, 0, 0)));

  const Eigen::Vector3d diagonal = Eigen::Vector3d(1, 1, 1).normalized();
  const auto corner = cube.first_hit({-1, -1, -1}, diagonal);  // through the vertex (0, 0, 0)
  ASSERT_TRUE(corner);
  EXPECT_NEAR(corner->distance, std::sqrt(3.0), 1e-12);
  EXPECT_LT(corner->point.norm(), 1e-12);
}

TEST(MeshIndex, RayThroughSharedEdgeHits) {
  const MeshIndex cube = index_of(unit_cube());
  // The bottom face is split along the diagonal x + y = 1; aim exactly at it.
  for (double x : {0.1, 0.25, 0.5, 0.9}) {
    const auto hit = cube.first_hit({x, 1.0 - x, -1.0}, {0, 0, 1});
    ASSERT_TRUE(hit) << "x = " << x;
    EXPECT_NEAR(hit->distance, 1.0, 1e-15);
    expect_consistent(cube, *hit);
  }
}

TEST(MeshIndex, RayMissesAndMaxDistance) {
  const MeshIndex cube = index_of(unit_cube());
  EXPECT_FALSE(cube.first_hit({2, 2, -1}, {0, 0, 1}));            // passes beside the cube
  EXPECT_FALSE(cube.first_hit({0.5, 0.5, -1}, {0, 0, -1}));       // points away from it
  EXPECT_FALSE(cube.first_hit({0.5, 0.5, -1}, {0, 0, 1}, 0.999));  // stops short
  const auto reached = cube.first_hit({0.5, 0.5, -1}, {0, 0, 1}, 1.0);
  ASSERT_TRUE(reached);
  EXPECT_NEAR(reached->distance, 1.0, 1e-15);
}

TEST(MeshIndex, SingleTriangleMesh) {
  Vertices v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Faces f(1, 3);
  f << 0, 1, 2;
  const MeshIndex tri(v, f);
  const auto hit = tri.first_hit({0.2, 0.3, 1}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_TRUE(hit->barycentric.isApprox(Eigen::Vector3d(0.5, 0.2, 0.3)));
  const SurfacePoint c = tri.closest_point({2, 2, 0});
  EXPECT_TRUE(c.point.isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
  EXPECT_NEAR(c.distance, std::sqrt(4.5), 1e-15);
}

TEST(MeshIndex, RaysTowardSphereCentreHitTheSurface) {
  const MeshIndex sphere = index_of(icosphere(3));
  // The polyhedron lies between its inscribed radius and 1; every ray from outside aimed at the
  // centre hits it, at a point in the plane of the face it names.
  const double inradius = 0.99;  // icosphere(3) faces are ~0.06 wide: sag < 0.002
  for (const auto& d : random_directions(200, 7)) {
    const Eigen::Vector3d origin = 3.0 * d;
    const auto hit = sphere.first_hit(origin, -d);
    ASSERT_TRUE(hit);
    expect_consistent(sphere, *hit);
    EXPECT_GE(hit->distance, 2.0 - 1e-12);
    EXPECT_LE(hit->distance, 3.0 - inradius);
    EXPECT_NEAR((hit->point - origin).norm(), hit->distance, 1e-12);
    EXPECT_NEAR(sphere.face_normal(hit->face).dot(hit->point - sphere.vertices().row(sphere.faces()(hit->face, 0)).transpose()),
                0.0, 1e-12);
    EXPECT_GT(sphere.face_normal(hit->face).dot(d), 0.9);  // the near side, not the far one
  }
}

TEST(MeshIndex, ClosestPointOnCubeIsAnalytic) {
  const MeshIndex cube = index_of(unit_cube());
  struct Case {
    Eigen::Vector3d query, expected;
  };
  const std::vector<Case> cases = {{{0.5, 0.5, -2}, {0.5, 0.5, 0}},
                                   {{2, 2, 2}, {1, 1, 1}},
                                   {{0.25, 3, 0.75}, {0.25, 1, 0.75}},
                                   {{0.5, 0.5, 0.1}, {0.5, 0.5, 0}},
                                   {{-1, 0.5, -1}, {0, 0.5, 0}}};
  for (const auto& c : cases) {
    const SurfacePoint s = cube.closest_point(c.query);
    EXPECT_LT((s.point - c.expected).norm(), 1e-15) << c.query.transpose();
    EXPECT_NEAR(s.distance, (c.query - c.expected).norm(), 1e-15);
    expect_consistent(cube, s);
  }
}

TEST(MeshIndex, ClosestPointToSphereVertexDirection) {
  // For a convex polyhedron inscribed in the unit sphere, the point nearest 3v (v a vertex) is v:
  // |3v - x| >= 3 - v.x >= 2 for every x with |x| <= 1, with equality only at x = v.
  const MeshIndex sphere = index_of(icosphere(3));
  for (int i = 0; i < sphere.vertices().rows(); i += 7) {
    const Eigen::Vector3d v = sphere.vertices().row(i).transpose();
    const SurfacePoint s = sphere.closest_point(3.0 * v);
    EXPECT_LT((s.point - v).norm(), 1e-12) << "vertex " << i;
    EXPECT_NEAR(s.distance, 2.0, 1e-12);
    expect_consistent(sphere, s);
  }
}

/// CGAL's own AABB-tree queries over the same triangles: an independent reference.
class CgalReference {
 public:
  using K = CGAL::Simple_cartesian<double>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, std::vector<K::Triangle_3>::const_iterator>>>;

  explicit CgalReference(const test::TestMesh& m) {
    for (int f = 0; f < m.faces.rows(); ++f) triangles_.emplace_back(point(m, f, 0), point(m, f, 1), point(m, f, 2));
    tree_.insert(triangles_.cbegin(), triangles_.cend());
    tree_.build();
  }

  Eigen::Vector3d closest(const Eigen::Vector3d& q) const { return to_eigen(tree_.closest_point(K::Point_3(q.x(), q.y(), q.z()))); }

  /// Index of the first face the ray hits, -1 when it misses.
  int first_hit_face(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    const K::Ray_3 ray(K::Point_3(o.x(), o.y(), o.z()), K::Vector_3(d.x(), d.y(), d.z()));
    const auto hit = tree_.first_intersected_primitive(ray);
    return hit ? static_cast<int>(*hit - triangles_.cbegin()) : -1;
  }

 private:
  static K::Point_3 point(const test::TestMesh& m, int f, int c) {
    const auto r = m.vertices.row(m.faces(f, c));
    return {r[0], r[1], r[2]};
  }
  static Eigen::Vector3d to_eigen(const K::Point_3& p) { return {p.x(), p.y(), p.z()}; }

  std::vector<K::Triangle_3> triangles_;
  Tree tree_;
};

TEST(MeshIndex, AgreesWithCgalQueries) {
  const auto mesh = icosphere(3);
  const MeshIndex index = index_of(mesh);
  const CgalReference reference(mesh);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> radius(0.2, 2.5);
  const auto directions = random_directions(300, 3);
  const auto aims = random_directions(300, 5);
  for (std::size_t i = 0; i < directions.size(); ++i) {
    const Eigen::Vector3d q = radius(rng) * directions[i];
    EXPECT_LT((index.closest_point(q).point - reference.closest(q)).norm(), 1e-12) << q.transpose();
    // Random rays practically never meet an edge, so the first face is unique.
    const auto ours = index.first_hit(q, aims[i]);
    EXPECT_EQ(ours ? ours->face : -1, reference.first_hit_face(q, aims[i])) << q.transpose();
  }
}

TEST(MeshIndex, BarycentricRoundTrip) {
  const MeshIndex sphere = index_of(icosphere(2));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> weight(-0.5, 1.5), offset(-0.1, 0.1);
  std::uniform_int_distribution<int> face(0, sphere.num_faces() - 1);
  for (int i = 0; i < 200; ++i) {
    const int f = face(rng);
    const double b = weight(rng), c = weight(rng);
    const Eigen::Vector3d w(1 - b - c, b, c);  // inside or outside the face
    SurfacePoint s;
    s.face = f;
    s.barycentric = w;
    // Moving off the plane along the normal does not change the weights of the projection.
    const Eigen::Vector3d p = reconstruct(sphere, s) + offset(rng) * sphere.face_normal(f);
    EXPECT_LT((sphere.barycentric(f, p) - w).norm(), 1e-10);
  }
}

TEST(MeshIndex, MovedIndexStillAnswers) {
  MeshIndex a = index_of(unit_cube());
  MeshIndex b = std::move(a);
  const auto hit = b.first_hit({0.5, 0.5, 2}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 1.0, 1e-15);
}

TEST(MeshIndex, ConcurrentQueriesMatchSerial) {
  const MeshIndex sphere = index_of(icosphere(4));
  const auto directions = random_directions(2000, 9);
  auto run = [&](std::vector<SurfacePoint>& hits, std::vector<SurfacePoint>& closest) {
    for (const auto& d : directions) {
      hits.push_back(*sphere.first_hit(2.0 * d, -d));
      closest.push_back(sphere.closest_point(0.5 * d));
    }
  };
  std::vector<SurfacePoint> serial_hits, serial_closest;
  run(serial_hits, serial_closest);

  constexpr int kThreads = 4;
  std::vector<std::vector<SurfacePoint>> hits(kThreads), closest(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) threads.emplace_back(run, std::ref(hits[t]), std::ref(closest[t]));
  for (auto& thread : threads) thread.join();

  for (int t = 0; t < kThreads; ++t) {
    ASSERT_EQ(hits[t].size(), directions.size());
    for (std::size_t i = 0; i < directions.size(); ++i) {
      EXPECT_EQ(hits[t][i].face, serial_hits[i].face);
      EXPECT_EQ(hits[t][i].point, serial_hits[i].point);
      EXPECT_EQ(closest[t][i].face, serial_closest[i].face);
      EXPECT_EQ(closest[t][i].point, serial_closest[i].point);
    }
  }
}

}  // namespace
}  // namespace freecover
