// RobotModel and solve_ik on the builtin Panda: per-call fk, jacobian, fk_and_jacobian, joint_frames
// and IK in each mode, as wall and thread-CPU medians / p95 (the machine is shared, see robot.md).
#include "bench_util.hpp"

#include <freecover/robot/ik.hpp>
#include <freecover/robot/robot_model.hpp>

#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

namespace {

using freecover::IkMode;
using freecover::IkOptions;
using freecover::RobotModel;

template <class F>
void report(const char* name, F&& body, int batch) {
  const auto wall = freecover::bench::time_per_call(body, 31, batch);
  const auto cpu = freecover::bench::cpu_time_per_call(body, 31, batch);
  std::printf("| %s | %.3f | %.3f | %.3f | %.3f |\n", name, wall.median * 1e6, wall.p95 * 1e6, cpu.median * 1e6,
              cpu.p95 * 1e6);
}

std::vector<Eigen::VectorXd> random_configurations(const RobotModel& robot, int count, double margin, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd q(robot.dof());
    for (int i = 0; i < robot.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(robot.limits().lower[i] + margin, robot.limits().upper[i] - margin)(rng);
    qs.push_back(q);
  }
  return qs;
}

}  // namespace

int main() {
  const RobotModel robot = RobotModel::builtin("panda");
  const int n = 1024;
  const std::vector<Eigen::VectorXd> qs = random_configurations(robot, n, 0.0, 1);
  double sink = 0;  // keeps the optimiser from dropping the calls

  std::printf("| call | wall median us | wall p95 us | CPU median us | CPU p95 us |\n|---|---|---|---|---|\n");
  report("fk", [&](int i) { sink += robot.fk(qs[i % n]).translation().x(); }, 1000);
  report("jacobian (returns a new matrix)", [&](int i) { sink += robot.jacobian(qs[i % n])(0, 0); }, 1000);
  Eigen::Isometry3d pose;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, robot.dof());
  report("fk_and_jacobian (reused output)", [&](int i) {
    robot.fk_and_jacobian(qs[i % n], pose, jac);
    sink += pose.translation().x() + jac(0, 0);
  }, 1000);
  report("joint_frames", [&](int i) { sink += robot.joint_frames(qs[i % n]).back().translation().x(); }, 1000);

  // IK as the path planner calls it: the target of q_true from a seed 0.01-0.05 rad away, TCP 10 cm out.
  const std::vector<Eigen::VectorXd> truths = random_configurations(robot, n, 0.2, 2);
  std::mt19937 rng(3);
  auto seeds_at = [&](double noise) {
    std::uniform_real_distribution<double> u(-noise, noise);
    std::vector<Eigen::VectorXd> seeds;
    for (Eigen::VectorXd q : truths) {
      for (Eigen::Index i = 0; i < q.size(); ++i) q[i] += u(rng);
      seeds.push_back(q);
    }
    return seeds;
  };
  const std::vector<Eigen::VectorXd> near_seeds = seeds_at(0.01), far_seeds = seeds_at(0.05);
  IkOptions options;
  options.tool = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1));
  std::vector<Eigen::Isometry3d> targets;
  for (const auto& q : truths) targets.push_back(robot.fk(q) * options.tool);
  int failures = 0;
  auto ik_case = [&](const char* name, IkMode mode, double cone, const std::vector<Eigen::VectorXd>& seeds) {
    IkOptions o = options;
    o.mode = mode;
    o.cone_angle = cone;
    report(name, [&](int i) {
      const auto r = freecover::solve_ik(robot, targets[i % n], seeds[i % n], o);
      failures += r.success ? 0 : 1;
      sink += r.q[0];
    }, 50);
  };
  ik_case("ik full, seed 0.01 rad away", IkMode::Full, 0, near_seeds);
  ik_case("ik full, seed 0.05 rad away", IkMode::Full, 0, far_seeds);
  ik_case("ik free_tool_z, seed 0.01 rad away", IkMode::FreeToolZ, 0, near_seeds);
  ik_case("ik tool_z_cone 0.1 rad, seed 0.01 rad away", IkMode::ToolZCone, 0.1, near_seeds);
  std::printf("\nIK failures: %d (sink %.3g)\n", failures, sink);
  return 0;
}
