// A cell controller's planning step without Python: read a planner config (planner_config.txt, as
// `python -m freecover_cpp run` writes it, or written with freecover::save_config) and a mesh (STL,
// OFF, PLY or OBJ through CGAL's readers), plan, and write the timed trajectory as CSV.
//
//   cell_controller CONFIG MESH [--units m|cm|mm|in] [--out trajectory.csv]
#include <freecover/config_io.hpp>
#include <freecover/planner.hpp>

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace {

using Point = CGAL::Simple_cartesian<double>::Point_3;

struct Arguments {
  std::string config;
  std::string mesh;
  double scale = 1.0;  // mesh units to metres
  std::string out = "trajectory.csv";
};

Arguments parse(int argc, char** argv) {
  static const std::map<std::string, double> units = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}};
  Arguments args;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--units" && i + 1 < argc) {
      const auto it = units.find(argv[++i]);
      if (it == units.end()) throw freecover::InvalidInputError(std::string("--units: unknown unit '") + argv[i] + "'");
      args.scale = it->second;
    } else if (a == "--out" && i + 1 < argc) {
      args.out = argv[++i];
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2)
    throw freecover::InvalidInputError("usage: cell_controller CONFIG MESH [--units m|cm|mm|in] [--out trajectory.csv]");
  args.config = positional[0];
  args.mesh = positional[1];
  return args;
}

/// Reads a triangle mesh with CGAL, in metres.
void read_mesh(const Arguments& args, freecover::Vertices& vertices, freecover::Faces& faces) {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(args.mesh, points, polygons) || polygons.empty())
    throw freecover::MeshError("cannot read a triangle mesh from '" + args.mesh + "'");
  vertices.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    vertices.row(static_cast<Eigen::Index>(i)) << args.scale * points[i].x(), args.scale * points[i].y(),
        args.scale * points[i].z();
  faces.resize(static_cast<Eigen::Index>(polygons.size()), 3);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    if (polygons[f].size() != 3)
      throw freecover::MeshError("'" + args.mesh + "': face " + std::to_string(f) + " has " +
                                 std::to_string(polygons[f].size()) + " corners; only triangles are planned on");
    for (int c = 0; c < 3; ++c) faces(static_cast<Eigen::Index>(f), c) = static_cast<int>(polygons[f][c]);
  }
}

/// The trajectory as `t,spray,q1..qN,dq1..dqN`, the format of the Python driver's trajectory.csv.
void write_trajectory(const std::string& path, const freecover::Trajectory& trajectory) {
  FILE* out = std::fopen(path.c_str(), "w");
  if (!out) throw freecover::InvalidInputError("cannot write '" + path + "'");
  const Eigen::Index n = trajectory.q.cols();
  std::fprintf(out, "t,spray");
  for (Eigen::Index j = 1; j <= n; ++j) std::fprintf(out, ",q%ld", static_cast<long>(j));
  for (Eigen::Index j = 1; j <= n; ++j) std::fprintf(out, ",dq%ld", static_cast<long>(j));
  std::fprintf(out, "\n");
  for (std::size_t i = 0; i < trajectory.time.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    std::fprintf(out, "%.9g,%d", trajectory.time[i], trajectory.spray[i]);
    for (Eigen::Index j = 0; j < n; ++j) std::fprintf(out, ",%.9g", trajectory.q(row, j));
    for (Eigen::Index j = 0; j < n; ++j) std::fprintf(out, ",%.9g", trajectory.dq(row, j));
    std::fprintf(out, "\n");
  }
  std::fclose(out);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Arguments args = parse(argc, argv);
    const freecover::Planner planner(freecover::load_config(args.config));
    freecover::Vertices vertices;
    freecover::Faces faces;
    read_mesh(args, vertices, faces);
    const freecover::PlanResult result = planner.plan(vertices, faces, [](const std::string& stage, double fraction) {
      if (fraction >= 1.0) std::fprintf(stderr, "  %s done\n", stage.c_str());
    });
    if (!result.feasible) {
      std::fprintf(stderr, "infeasible (%s): %s\n", result.failed_stage.c_str(), result.reason.c_str());
      return 3;
    }
    write_trajectory(args.out, result.trajectory);
    std::printf("planned %zu waypoints, %zu trajectory samples, %.2f min; wrote %s\n", result.waypoints().size(),
                result.trajectory.time.size(), result.trajectory.duration() / 60.0, args.out.c_str());
    return 0;
  } catch (const freecover::Error& e) {
    std::fprintf(stderr, "cell_controller: %s\n", e.what());
    return 2;
  }
}
