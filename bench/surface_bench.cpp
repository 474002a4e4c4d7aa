// Benchmark of the surface area: uv map and uv map + grid (1 cm cells) on meshes like the paper's
// four examples and on refined SoTR corners of 10k to 1M faces. Prints medians and p95 per call.
#include "bench_util.hpp"
#include "../tests/cpp/surface/analytic_surfaces.hpp"

#include <freecover/surface/uv_grid.hpp>
#include <freecover/surface/uv_map.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace freecover;

namespace {

struct Row {
  const char* name;
  testing::AnalyticSurface surface;
};

void run(const Row& row, std::vector<std::pair<double, double>>& scaling) {
  const MeshIndex mesh(row.surface.vertices, row.surface.faces);
  const int faces = mesh.num_faces();
  const int batch = std::max(1, 20000 / faces);
  const int repeats = faces > 200000 ? 5 : 21;
  const auto map_stats = bench::time_per_call(
      [&](int) { build_uv_map(mesh, row.surface.type, row.surface.frame); }, repeats, batch);
  int cells = 0;
  const auto grid_stats = bench::time_per_call(
      [&](int) {
        const UvGrid grid(mesh, build_uv_map(mesh, row.surface.type, row.surface.frame), 0.01, 0.01);
        cells = grid.size();
      },
      repeats, batch);
  std::printf("%-22s %-5s %8d faces %7d cells | uv map median %9.3f ms p95 %9.3f ms | map+grid median %9.3f ms p95 %9.3f ms\n",
              row.name, to_string(row.surface.type), faces, cells, 1e3 * map_stats.median, 1e3 * map_stats.p95,
              1e3 * grid_stats.median, 1e3 * grid_stats.p95);
  if (row.surface.type == SurfaceType::SoTR) scaling.emplace_back(faces, grid_stats.median);
}

}  // namespace

int main() {
  std::vector<Row> rows;
  rows.push_back({"curvy-like", testing::extruded_sine(17, 2)});           // 68 faces
  rows.push_back({"cone-like", testing::cone(testing::kPi / 2, 8, 2)});    // 32 faces
  rows.push_back({"vase-like (bell)", testing::bell(testing::kPi, 62, 30)});  // 3720 faces
  rows.push_back({"corner-like", testing::l_wall(115, 40)});               // 9200 faces
  rows.push_back({"corner 10k", testing::l_wall(125, 40)});
  rows.push_back({"corner 100k", testing::l_wall(395, 127)});
  rows.push_back({"corner 1M", testing::l_wall(1250, 400)});
  std::vector<std::pair<double, double>> scaling;
  for (const Row& row : rows) run(row, scaling);
  // Exponent of t ~ n^k between the smallest and the largest refined corner.
  const auto& a = scaling[1];
  const auto& b = scaling.back();
  std::printf("scaling exponent (map+grid, %.0f -> %.0f faces): %.2f\n", a.first, b.first,
              std::log(b.second / a.second) / std::log(b.first / a.first));
}
