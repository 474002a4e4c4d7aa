// Benchmark of the surface area: uv map and uv map + grid (1 cm cells) on the four bundled example
// meshes (read from python/freecover_cpp/examples_data with their arr1.yaml units and S_f), on
// analytic meshes like them and on refined SoTR corners of 10k to 1M faces. Prints this thread's CPU
// time per call, median and p95 (the machine is shared: wall time would count the other processes).
#include "bench_util.hpp"
#include "../tests/cpp/surface/analytic_surfaces.hpp"

#include <freecover/surface/uv_grid.hpp>
#include <freecover/surface/uv_map.hpp>

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

using namespace freecover;

namespace {

struct Row {
  std::string name;
  testing::AnalyticSurface surface;
  bool refined = false;  // one of the refined corners that give the scaling exponent
};

/// A bundled example mesh in metres (`scale` = metres per mesh unit), read with CGAL as the cell
/// controller does; the S_f offset is given in mesh units, as in the job files.
Row example(const char* name, const char* file, double scale, SurfaceType type, const Eigen::Vector3d& sf_xyz) {
  const std::string path = std::string(FREECOVER_EXAMPLES_DIR) + "/" + name + "/" + file;
  std::vector<CGAL::Simple_cartesian<double>::Point_3> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons) || polygons.empty())
    throw std::runtime_error("cannot read " + path);
  Row row{std::string(name) + " (bundled)", {}};
  row.surface.type = type;
  row.surface.vertices.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    row.surface.vertices.row(static_cast<Eigen::Index>(i)) << scale * points[i].x(), scale * points[i].y(),
        scale * points[i].z();
  row.surface.faces.resize(static_cast<Eigen::Index>(polygons.size()), 3);
  for (std::size_t f = 0; f < polygons.size(); ++f)
    for (int c = 0; c < 3; ++c) row.surface.faces(static_cast<Eigen::Index>(f), c) = static_cast<int>(polygons[f].at(c));
  row.surface.frame = Eigen::Isometry3d::Identity();
  row.surface.frame.translation() = scale * sf_xyz;  // rpy 0 in all four arr1.yaml
  return row;
}

void run(const Row& row, std::vector<std::pair<double, double>>& scaling) {
  const MeshIndex mesh(row.surface.vertices, row.surface.faces);
  const int faces = mesh.num_faces();
  const int batch = std::max(1, 20000 / faces);
  const int repeats = faces > 200000 ? 5 : 21;
  const auto map_stats = bench::cpu_time_per_call(
      [&](int) { build_uv_map(mesh, row.surface.type, row.surface.frame); }, repeats, batch);
  int cells = 0;
  const auto grid_stats = bench::cpu_time_per_call(
      [&](int) {
        const UvGrid grid(mesh, build_uv_map(mesh, row.surface.type, row.surface.frame), 0.01, 0.01);
        cells = grid.size();
      },
      repeats, batch);
  std::printf("%-22s %-5s %8d faces %7d cells | uv map median %9.3f ms p95 %9.3f ms | map+grid median %9.3f ms p95 %9.3f ms\n",
              row.name.c_str(), to_string(row.surface.type), faces, cells, 1e3 * map_stats.median, 1e3 * map_stats.p95,
              1e3 * grid_stats.median, 1e3 * grid_stats.p95);
  if (row.refined) scaling.emplace_back(faces, grid_stats.median);
}

}  // namespace

/// `surface_bench [NAME]` runs only the rows whose name starts with NAME (to profile one mesh).
int main(int argc, char** argv) {
  const std::string only = argc > 1 ? argv[1] : "";
  std::vector<Row> rows;
  rows.push_back(example("curvy", "curvy.stl", 1.0, SurfaceType::SoT, {0, -0.2, 0}));
  rows.push_back(example("cone", "cone.stl", 0.01, SurfaceType::SoR, {0, 0, 0}));
  rows.push_back(example("vase", "vase.ply", 0.001, SurfaceType::SoR, {0, 0, 0}));
  rows.push_back(example("corner", "corner.obj", 0.001, SurfaceType::SoTR, {0, -250, 0}));
  rows.push_back({"curvy-like", testing::extruded_sine(17, 2)});              // 68 faces
  rows.push_back({"cone-like", testing::cone(testing::kPi / 2, 8, 2)});       // 32 faces
  rows.push_back({"vase-like (bell)", testing::bell(testing::kPi, 62, 30)});  // 3720 faces
  rows.push_back({"corner-like", testing::l_wall(115, 40)});                  // 9200 faces
  rows.push_back({"corner 10k", testing::l_wall(125, 40), true});
  rows.push_back({"corner 100k", testing::l_wall(395, 127), true});
  rows.push_back({"corner 1M", testing::l_wall(1250, 400), true});
  // The same corner as a scan: 0.3 mm of Gaussian noise along the normals (issue 15: within 1.5x of the clean time).
  rows.push_back({"noisy corner 1M", testing::with_normal_noise(testing::l_wall(1250, 400), 0.3e-3, 1)});
  std::vector<std::pair<double, double>> scaling;
  for (const Row& row : rows)
    if (row.name.rfind(only, 0) == 0) run(row, scaling);
  if (scaling.size() < 2) return 0;
  // Exponent of t ~ n^k between the smallest and the largest refined corner, and between neighbours.
  for (std::size_t i = 1; i < scaling.size(); ++i) {
    const auto& a = scaling[i - 1];
    const auto& b = scaling[i];
    std::printf("scaling exponent (map+grid, %.0f -> %.0f faces): %.2f\n", a.first, b.first,
                std::log(b.second / a.second) / std::log(b.first / a.first));
  }
  const auto& a = scaling.front();
  const auto& b = scaling.back();
  std::printf("scaling exponent (map+grid, %.0f -> %.0f faces): %.2f\n", a.first, b.first,
              std::log(b.second / a.second) / std::log(b.first / a.first));
}
