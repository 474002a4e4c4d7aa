// MeshIndex on a ~100k-face wavy height field: build time, first_hit and closest_point per query.
#include "bench_util.hpp"

#include <freecover/geometry/mesh_index.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

namespace {

using freecover::Faces;
using freecover::MeshIndex;
using freecover::Vertices;

/// A 1 m x 1 m height field z = 0.05 sin(4 pi x) cos(3 pi y) on an n x n vertex grid (2 (n-1)^2 faces).
void wavy_height_field(int n, Vertices& vertices, Faces& faces) {
  constexpr double kPi = 3.14159265358979323846;
  vertices.resize(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = static_cast<double>(i) / (n - 1), y = static_cast<double>(j) / (n - 1);
      vertices.row(i * n + j) << x, y, 0.05 * std::sin(4 * kPi * x) * std::cos(3 * kPi * y);
    }
  faces.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j, b = a + n, c = a + 1, d = b + 1;
      faces.row(f++) << a, b, c;
      faces.row(f++) << c, b, d;
    }
}

/// Prints wall-clock and CPU-time statistics of `body`, per call, in microseconds.
template <class F>
void report(const char* what, F&& body, int repeats, int batch) {
  const auto wall = freecover::bench::time_per_call(body, repeats, batch);
  const auto cpu = freecover::bench::cpu_time_per_call(body, repeats, batch);
  std::printf("%-36s wall median %9.3f p95 %9.3f | cpu median %9.3f p95 %9.3f  (us)\n", what, wall.median * 1e6,
              wall.p95 * 1e6, cpu.median * 1e6, cpu.p95 * 1e6);
}

}  // namespace

int main() {
  Vertices vertices;
  Faces faces;
  wavy_height_field(224, vertices, faces);
  std::printf("mesh: %ld vertices, %ld faces (wavy height field, 1 m x 1 m)\n", static_cast<long>(vertices.rows()),
              static_cast<long>(faces.rows()));

  report("build (validate + copy + tree)", [&](int) { MeshIndex index(vertices, faces); }, 7, 1);

  const MeshIndex index(vertices, faces);
  constexpr int kQueries = 4096;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0), tilt(-0.3, 0.3), height(0.1, 0.5);
  std::uniform_real_distribution<double> mm2(-0.002, 0.002), cm2(-0.02, 0.02);
  std::vector<Eigen::Vector3d> origins, directions, near_points, mid_points, far_points;
  for (int i = 0; i < kQueries; ++i) {
    origins.emplace_back(0.1 + 0.8 * unit(rng), 0.1 + 0.8 * unit(rng), height(rng));
    directions.emplace_back(tilt(rng), tilt(rng), -1.0);  // down onto the surface, up to ~23 deg off vertical
    // Points near the surface (snapping grid points or TCP projections), and farther ones, where
    // many more boxes are as near as the surface itself.
    const Eigen::Vector3d on_surface = index.first_hit(Eigen::Vector3d(unit(rng), unit(rng), 1.0), {0, 0, -1})->point;
    near_points.push_back(on_surface + Eigen::Vector3d(mm2(rng), mm2(rng), mm2(rng)));
    mid_points.push_back(on_surface + Eigen::Vector3d(cm2(rng), cm2(rng), cm2(rng)));
    far_points.emplace_back(unit(rng), unit(rng), tilt(rng));
  }

  int hits = 0;
  for (int i = 0; i < kQueries; ++i) hits += index.first_hit(origins[i], directions[i]).has_value();
  std::printf("first_hit: %d of %d rays hit\n", hits, kQueries);

  double sink = 0.0;  // keeps the queries from being optimised away
  report("first_hit (rays onto the surface)", [&](int i) {
    const auto hit = index.first_hit(origins[i % kQueries], directions[i % kQueries]);
    sink += hit ? hit->distance : 0.0;
  }, 31, kQueries);
  report("first_hit (rays that miss)", [&](int i) {
    sink += index.first_hit(origins[i % kQueries], {0.0, 0.0, 1.0}).has_value();
  }, 31, kQueries);
  auto closest = [&](const char* name, const std::vector<Eigen::Vector3d>& points) {
    report(name, [&](int i) { sink += index.closest_point(points[i % kQueries]).distance; }, 31, kQueries / 4);
  };
  closest("closest_point (within 3.5 mm)", near_points);
  closest("closest_point (within 3.5 cm)", mid_points);
  closest("closest_point (within 0.3 m)", far_points);

  std::printf("(checksum %.6f)\n", sink);
  return 0;
}
