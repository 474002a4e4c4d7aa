// Pattern placement time on example-like uv grids (1 cm cells): raster with the automatic start-direction
// search (36 directions), raster at a fixed direction, spiral and dual spiral. Prints median and p95 per plan().
#include "bench_util.hpp"

#include "../tests/cpp/surface/analytic_surfaces.hpp"

#include <freecover/geometry/mesh_index.hpp>
#include <freecover/pattern/pattern_planner.hpp>
#include <freecover/surface/uv_grid.hpp>

#include <cstdio>
#include <memory>

using namespace freecover;

namespace {

struct Case {
  const char* name;
  testing::AnalyticSurface surface;
};

void run(const Case& c) {
  const MeshIndex mesh(c.surface.vertices, c.surface.faces);
  UvMap map;
  map.type = c.surface.type;
  map.frame = c.surface.frame;
  map.vertex_uv = c.surface.uv;
  const UvGrid grid(mesh, map, 0.01, 0.01);
  const auto edges = all_neighbour_edges(grid);
  struct Variant {
    const char* label;
    PatternKind kind;
    std::optional<double> direction;
  };
  for (const Variant& v : {Variant{"raster auto", PatternKind::Raster, std::nullopt},
                           Variant{"raster 0 deg", PatternKind::Raster, 0.0},
                           Variant{"spiral", PatternKind::Spiral, std::nullopt},
                           Variant{"dual spiral", PatternKind::DualSpiral, std::nullopt}}) {
    PatternOptions o;
    o.kind = v.kind;
    o.spacing = 0.03;
    o.direction = v.direction;
    const PatternPlanner planner(grid, edges, o);
    std::size_t waypoints = 0;
    const bench::Stats s = bench::time_per_call([&](int) { waypoints = planner.plan().waypoints.size(); }, 21, 5);
    std::printf("%-14s %5d cells  %-13s %6zu waypoints  median %7.3f ms  p95 %7.3f ms\n", c.name, grid.size(),
                v.label, waypoints, s.median * 1e3, s.p95 * 1e3);
  }
}

}  // namespace

int main() {
  for (const Case& c : {Case{"curvy (SoT)", testing::extruded_sine()}, Case{"cone (SoR)", testing::cone()},
                        Case{"cylinder (SoR)", testing::cylinder()}})
    run(c);
  return 0;
}
