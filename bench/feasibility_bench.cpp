// Feasibility (Algorithms 1-2) on surfaces shaped like the four examples, all three search variants:
// the whole check, the run's own pair checks (FeasibilityResult::pair_us), and each edge's
// Algorithm 2 search (check_pair) timed alone. The bundled examples: bench/feasibility_examples.py.
//   build/<dir>/bench/feasibility_bench
#include "bench_util.hpp"

#include <freecover/feasibility/feasibility_checker.hpp>
#include <freecover/surface/uv_map.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

using namespace freecover;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A (nu x nv)-quad mesh of p(s, t), s, t in [0, 1]; winding normal along dp/ds x dp/dt.
void parametric_mesh(int nu, int nv, const std::function<Eigen::Vector3d(double, double)>& p, Vertices& v, Faces& f) {
  v.resize((nu + 1) * (nv + 1), 3);
  f.resize(2 * nu * nv, 3);
  auto id = [&](int i, int j) { return j * (nu + 1) + i; };
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) v.row(id(i, j)) = p(double(i) / nu, double(j) / nv).transpose();
  int t = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      f.row(t++) << id(i, j), id(i + 1, j), id(i + 1, j + 1);
      f.row(t++) << id(i, j), id(i + 1, j + 1), id(i, j + 1);
    }
}

Eigen::Isometry3d frame(const Eigen::Vector3d& origin, const Eigen::Vector3d& x, const Eigen::Vector3d& z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = x.normalized();
  t.linear().col(2) = z.normalized();
  t.linear().col(1) = t.linear().col(2).cross(t.linear().col(0));
  t.translation() = origin;
  return t;
}

struct Scene {
  std::string name;
  SurfaceType type;
  Eigen::Isometry3d frame;
  Vertices v;
  Faces f;
};

/// Surfaces in the Panda's workspace, robot base at the origin, tool side facing the base.
std::vector<Scene> scenes() {
  std::vector<Scene> out;
  // curvy: a wavy sheet, swept (SoT) along world x.
  Scene curvy{"curvy (SoT sheet)", SurfaceType::SoT, frame({0.5, 0, 0.22}, {0, 0, 1}, {1, 0, 0}), {}, {}};
  parametric_mesh(40, 40, [](double s, double t) {
    return Eigen::Vector3d(0.35 + 0.3 * s, -0.2 + 0.4 * t, 0.22 + 0.03 * std::sin(2 * kPi * t) * std::cos(kPi * s));
  }, curvy.v, curvy.f);
  out.push_back(std::move(curvy));
  // corner: a V-shaped valley with a sharp edge along world x (SoT).
  Scene corner{"corner (SoT, sharp edge)", SurfaceType::SoT, frame({0.5, 0, 0.2}, {0, 0, 1}, {1, 0, 0}), {}, {}};
  parametric_mesh(30, 40, [](double s, double t) {
    const double y = -0.15 + 0.3 * t;
    return Eigen::Vector3d(0.38 + 0.25 * s, y, 0.2 + 0.15 * std::abs(y));  // 17 deg crease
  }, corner.v, corner.f);
  out.push_back(std::move(corner));
  // cone and vase: the quarter of a surface of revolution facing the base, axis vertical at x = 0.62.
  const Eigen::Vector3d axis(0.62, 0, 0.05);
  auto revolved = [&](const std::string& name, std::function<double(double)> radius, int nu, int nv) {
    Scene s{name, SurfaceType::SoR, frame(axis, {-1, 1, 0}, {0, 0, 1}), {}, {}};  // phi = 0 at 135 deg
    parametric_mesh(nu, nv, [&](double a, double b) {
      const double phi = 0.75 * kPi + 0.5 * kPi * a, z = 0.3 * b;  // world angle 135..225 deg
      return Eigen::Vector3d(axis.x() + radius(z) * std::cos(phi), radius(z) * std::sin(phi), axis.z() + z);
    }, s.v, s.f);
    out.push_back(std::move(s));
  };
  revolved("cone (SoR, quarter)", [](double z) { return 0.16 - 0.25 * z; }, 40, 30);
  revolved("vase (SoR, quarter, 3744 faces)",
           [](double z) { return 0.10 + 0.04 * std::sin(1.5 * kPi * z / 0.3); }, 48, 39);
  return out;
}

int facing_base(const MeshIndex& mesh) {
  double score = 0;
  for (int i = 0; i < mesh.num_faces(); ++i) {
    const auto& f = mesh.faces().row(i);
    const Eigen::Vector3d c =
        (mesh.vertices().row(f[0]) + mesh.vertices().row(f[1]) + mesh.vertices().row(f[2])).transpose() / 3;
    score += face_area(mesh.vertices(), mesh.faces(), i) * mesh.face_normal(i).dot(-c.normalized());
  }
  return score >= 0 ? 1 : -1;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main() {
  const RobotModel robot = RobotModel::builtin("panda");
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.1);
  Eigen::VectorXd start(7);
  start << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4;
  TaskConstraints task;
  task.offset = 0.10;
  task.max_angle = 10 * kPi / 180;
  const double cell = 0.01;

  std::printf("feasibility_bench: Panda, tool 0.1 m, d = 0.10 m, alpha = 10 deg, cells 1 cm, step 0.5 deg\n");
  for (const Scene& s : scenes()) {
    const MeshIndex mesh(s.v, s.f);
    const int sign = facing_base(mesh);
    const UvGrid grid(mesh, build_uv_map(mesh, s.type, s.frame), cell, cell, sign);
    const TaskConstraintEvaluator constraints(robot, tool, mesh, grid, sign, task);
    std::printf("\n%s: %d faces, %d cells, offset tolerance %.1f mm\n", s.name.c_str(), mesh.num_faces(), grid.size(),
                1000 * constraints.offset_tolerance());
    std::vector<FeasibilityResult> results;
    const SearchVariant variants[] = {SearchVariant::Paper, SearchVariant::PseudoInverse, SearchVariant::IkWalk};
    for (SearchVariant variant : variants) {
      FeasibilityOptions options;
      options.variant = variant;
      const FeasibilityChecker checker(constraints, robot, options);
      std::vector<double> whole;
      FeasibilityResult r;
      for (int repeat = 0; repeat < 3; ++repeat) {
        const auto t0 = std::chrono::steady_clock::now();
        r = checker.run(start);
        whole.push_back(seconds_since(t0));
      }
      const bench::Stats w = bench::summarize(whole);
      // Each edge's search again, timed alone, from the configuration the run kept in its first cell.
      std::vector<double> pair_time, pair_jcells;
      for (auto [a, b] : r.edges) {
        const auto t0 = std::chrono::steady_clock::now();
        const PairCheck pair = checker.check_pair(r.cell_q[a], a, b);
        pair_time.push_back(seconds_since(t0));
        pair_jcells.push_back(static_cast<double>(pair.jcells_visited));
      }
      const bench::Stats pt = bench::summarize(pair_time), pj = bench::summarize(pair_jcells);
      const bench::Stats own = bench::summarize(std::vector<double>(r.pair_us.begin(), r.pair_us.end()));
      std::printf("  %-15s whole check median %7.3f s (min %.3f) | feasible %d, components %d, edges %zu, pairs %lld "
                  "(exhausted %lld, budget %lld), J-cells %lld | run's pair checks median %6.1f us, p95 %7.1f us | "
                  "check_pair per edge median %6.1f us, p95 %7.1f us, J-cells median %.0f, p95 %.0f\n",
                  to_string(variant), w.median, w.min, int(r.feasible), r.num_components, r.edges.size(),
                  static_cast<long long>(r.pairs_checked), static_cast<long long>(r.pairs_exhausted),
                  static_cast<long long>(r.pairs_budget_reached), static_cast<long long>(r.jcells_visited),
                  own.median, own.p95, 1e6 * pt.median, 1e6 * pt.p95, pj.median, pj.p95);
      if (!r.feasible) std::printf("    reason: %s\n", r.reason.c_str());
      results.push_back(std::move(r));
    }
    for (size_t v = 1; v < results.size(); ++v) {
      int same = 0;
      for (int c = 0; c < grid.size(); ++c) same += (results[0].component[c] == 0) == (results[v].component[c] == 0);
      std::printf("  paper and %s agree on feasibility: %s; on %d of %d cells' reachability\n", to_string(variants[v]),
                  results[0].feasible == results[v].feasible ? "yes" : "NO", same, grid.size());
    }
  }
  return 0;
}
