// Collision query per configuration: the builtin Panda (10 capsules) with a 20 mm x 100 mm tool body
// against a 10k-face part, at configurations with the TCP on the part's surface normal at the standoff
// (what Stage B and the trajectory check ask) and at random configurations within the limits (many of
// them folded into the part or the arm itself, the worst case: a colliding pair also measures its depth).
#include "bench_util.hpp"

#include <freecover/collision/collision_world.hpp>
#include <freecover/robot/ik.hpp>

#include <cmath>
#include <cstdio>
#include <random>

using namespace freecover;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A wavy dome (a quarter of a bumpy sphere of radius 0.2 m) of 2 * n * m faces, centred at `at`.
void dome(int n, int m, const Eigen::Vector3d& at, Vertices& v, Faces& f) {
  v.resize((n + 1) * (m + 1), 3);
  f.resize(2 * n * m, 3);
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i <= n; ++i) {
      const double th = 0.25 * kPi + 0.5 * kPi * i / n, ph = -0.5 * kPi + kPi * j / m;
      const double r = 0.2 * (1.0 + 0.03 * std::sin(9 * th) * std::cos(7 * ph));
      v.row(id(i, j)) = (at + r * Eigen::Vector3d(-std::cos(th), std::sin(th) * std::sin(ph), std::sin(th) * std::cos(ph))).transpose();
    }
  int t = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      f.row(t++) << id(i, j), id(i + 1, j), id(i + 1, j + 1);
      f.row(t++) << id(i, j), id(i + 1, j + 1), id(i, j + 1);
    }
}

}  // namespace

int main() {
  const RobotModel panda = RobotModel::builtin("panda");
  Vertices v;
  Faces f;
  dome(50, 100, Eigen::Vector3d(0.75, 0, 0.35), v, f);
  CollisionOptions o;
  o.tool_body = CollisionBody{"tool", CollisionShape::make_cylinder(0.02, 0.10), Eigen::Isometry3d::Identity()};
  o.tool_body->pose.translation() = Eigen::Vector3d(0, 0, 0.05);
  const auto t0 = std::chrono::steady_clock::now();
  const CollisionWorld world(panda, v, f, o);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double margin = world.stride_margin(0.5 * kPi / 180);

  // Configurations with the TCP 0.1 m in front of dome points (the tool facing the surface): IK from ready.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.2);
  Eigen::VectorXd ready(7);
  ready << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  std::vector<Eigen::VectorXd> near;
  for (int k = 0; k < f.rows() && near.size() < 400; k += 37) {
    const Eigen::Vector3d p = (v.row(f(k, 0)) + v.row(f(k, 1)) + v.row(f(k, 2))).transpose() / 3.0;
    const Eigen::Vector3d normal = (p - Eigen::Vector3d(0.75, 0, 0.35)).normalized();
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d z = -normal, x = z.unitOrthogonal();
    target.linear() << x, z.cross(x), z;
    target.translation() = p + 0.1 * normal;
    IkOptions ik;
    ik.mode = IkMode::FreeToolZ;
    ik.tool = tool;
    const IkResult r = solve_ik(panda, target, ready, ik);
    if (r.success) near.push_back(r.q);
  }
  std::mt19937 rng(7);
  std::vector<Eigen::VectorXd> random;
  const JointLimits& lim = panda.limits();
  for (int k = 0; k < 400; ++k) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = std::uniform_real_distribution<double>(lim.lower[i], lim.upper[i])(rng);
    random.push_back(q);
  }
  int colliding_near = 0, colliding_random = 0;
  for (const auto& q : near) colliding_near += world.check_motion(q, Eigen::VectorXd::Constant(7, 0.5 * kPi / 180)).colliding;
  for (const auto& q : random) colliding_random += world.check_motion(q, Eigen::VectorXd::Constant(7, 0.5 * kPi / 180)).colliding;
  // Per configuration: its mean over 20 calls (thread CPU time); then the median and p95 over configurations.
  const auto per_configuration = [&](const std::vector<Eigen::VectorXd>& qs, auto&& query, int calls) {
    std::vector<double> times;
    for (const Eigen::VectorXd& q : qs) {
      const double t = bench::thread_cpu_seconds();
      for (int k = 0; k < calls; ++k) (void)query(q);
      times.push_back((bench::thread_cpu_seconds() - t) / calls);
    }
    return bench::summarize(times);
  };
  const Eigen::VectorXd step = Eigen::VectorXd::Constant(7, 0.5 * kPi / 180);
  const auto check = [&](const Eigen::VectorXd& q) { return world.check_motion(q, step); };
  const bench::Stats sn = per_configuration(near, check, 20);
  const bench::Stats sr = per_configuration(random, check, 20);
  const bench::Stats sc = per_configuration(near, [&](const Eigen::VectorXd& q) { return world.closest(q); }, 1);
  std::printf("part: %ld faces; world built in %.1f ms; %zu bodies, %zu pairs; largest Stage B pair margin %.1f mm\n",
              static_cast<long>(f.rows()), 1e3 * build_s, world.body_names().size(), world.checked_pairs().size(), 1e3 * margin);
  std::printf("| query | configurations | colliding | median us | p95 us |\n|---|---|---|---|---|\n");
  std::printf("| check_motion(q, 0.5 deg steps), TCP at the standoff over the part | %zu | %d | %.1f | %.1f |\n", near.size(),
              colliding_near, 1e6 * sn.median, 1e6 * sn.p95);
  std::printf("| check_motion(q, 0.5 deg steps), random within the limits | %zu | %d | %.1f | %.1f |\n", random.size(), colliding_random,
              1e6 * sr.median, 1e6 * sr.p95);
  std::printf("| closest(q) (unbounded distances), TCP at the standoff | %zu | - | %.1f | %.1f |\n", near.size(),
              1e6 * sc.median, 1e6 * sc.p95);
  return 0;
}
