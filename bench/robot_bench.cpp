// RobotModel and solve_ik on the builtin Panda: per-call fk, jacobian, fk_and_jacobian, joint_frames
// and IK in each mode, as wall and thread-CPU medians / p95 (the machine is shared, see robot.md);
// then the IK's quality: success from random seeds, and the joint jump of 1 cm chain steps.
#include "bench_util.hpp"

#include <freecover/robot/ik.hpp>
#include <freecover/robot/robot_model.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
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

struct ModeCase {
  const char* name;
  IkMode mode;
  double cone_angle;  // rad
};

const ModeCase kModes[] = {{"full", IkMode::Full, 0.0},
                           {"free_tool_z", IkMode::FreeToolZ, 0.0},
                           {"tool_z_cone 0.1 rad", IkMode::ToolZCone, 0.1}};

IkOptions planner_options(const ModeCase& m) {
  IkOptions o;
  o.mode = m.mode;
  o.cone_angle = m.cone_angle;
  o.tool = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1));
  return o;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

// (a) Reachable targets (fk of random q*) from random seeds anywhere within the limits.
void random_seed_quality(const RobotModel& robot, int count) {
  std::printf("\n| mode, %d targets from random seeds | success %% | CPU median us | CPU p95 us |\n|---|---|---|---|\n",
              count);
  const std::vector<Eigen::VectorXd> truths = random_configurations(robot, count, 0.0, 11);
  const std::vector<Eigen::VectorXd> seeds = random_configurations(robot, count, 0.0, 12);
  for (const ModeCase& m : kModes) {
    const IkOptions o = planner_options(m);
    int ok = 0;
    std::vector<double> cpu;
    for (int k = 0; k < count; ++k) {
      const Eigen::Isometry3d target = robot.fk(truths[k]) * o.tool;
      const double t0 = freecover::bench::thread_cpu_seconds();
      ok += freecover::solve_ik(robot, target, seeds[k], o).success ? 1 : 0;
      cpu.push_back(freecover::bench::thread_cpu_seconds() - t0);
    }
    std::printf("| %s | %.1f | %.1f | %.1f |\n", m.name, 100.0 * ok / count, percentile(cpu, 0.5) * 1e6,
                percentile(cpu, 0.95) * 1e6);
  }
}

// q* with one random joint within 10 deg of one of its limits (the rest uniform within the limits).
std::vector<Eigen::VectorXd> near_limit_configurations(const RobotModel& robot, int count, unsigned seed) {
  std::vector<Eigen::VectorXd> qs = random_configurations(robot, count, 0.0, seed);
  std::mt19937 rng(seed + 1);
  const double ten_deg = 10.0 * 3.14159265358979323846 / 180.0;
  for (Eigen::VectorXd& q : qs) {
    const int i = std::uniform_int_distribution<int>(0, robot.dof() - 1)(rng);
    const double inset = std::uniform_real_distribution<double>(0.0, ten_deg)(rng);
    q[i] = std::bernoulli_distribution(0.5)(rng) ? robot.limits().lower[i] + inset : robot.limits().upper[i] - inset;
  }
  return qs;
}

// The chain step solved as a continuation: the move and turn in 20 equal sub-steps, each seeded
// from the last. It tracks the solution set from q* and so tells whether a nearby solution exists.
std::optional<Eigen::VectorXd> continuation(const RobotModel& robot, const Eigen::Isometry3d& start,
                                            const Eigen::Vector3d& move, const Eigen::Vector3d& axis, double turn,
                                            const Eigen::VectorXd& q_star, const IkOptions& o) {
  Eigen::VectorXd q = q_star;
  for (int k = 1; k <= 20; ++k) {
    Eigen::Isometry3d target = start * Eigen::AngleAxisd(turn * k / 20.0, axis);
    target.translation() += move * (k / 20.0);
    const freecover::IkResult r = freecover::solve_ik(robot, target, q, o);
    if (!r.success) return std::nullopt;
    q = r.q;
  }
  return q;
}

// (b) Chain steps: the target of q* moved 1 cm in a random direction and turned 0.02 rad about a
// random axis, solved seeded from q*; the jump is |q - q*|_inf over the successes. Usable: a
// success with a jump <= 0.35 rad (a path planner's limit). Avoidable: the continuation succeeds
// with a jump <= 0.35 rad, but the direct call fails or jumps farther.
void chain_quality(const RobotModel& robot, const char* what, const std::vector<Eigen::VectorXd>& truths) {
  std::printf("\n| mode, 1 cm steps from q* %s (%zu) | success %% | jump median rad | jump p95 rad | jump max rad "
              "| jumps > 0.35 rad | usable % | avoidable failures | avoidable jumps | CPU median us | CPU p95 us |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|\n",
              what, truths.size());
  for (const ModeCase& m : kModes) {
    const IkOptions o = planner_options(m);
    std::mt19937 rng(21);
    std::normal_distribution<double> normal;
    int ok = 0, big = 0, avoidable_failures = 0, avoidable_jumps = 0;
    std::vector<double> jumps, cpu;
    for (const Eigen::VectorXd& q_star : truths) {
      const Eigen::Vector3d move = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized() * 0.01;
      const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      const Eigen::Isometry3d start = robot.fk(q_star) * o.tool;
      Eigen::Isometry3d target = start * Eigen::AngleAxisd(0.02, axis);
      target.translation() += move;
      const double t0 = freecover::bench::thread_cpu_seconds();
      const freecover::IkResult r = freecover::solve_ik(robot, target, q_star, o);
      cpu.push_back(freecover::bench::thread_cpu_seconds() - t0);
      const double jump = (r.q - q_star).cwiseAbs().maxCoeff();
      const auto tracked = continuation(robot, start, move, axis, 0.02, q_star, o);
      const bool nearby = tracked && (*tracked - q_star).cwiseAbs().maxCoeff() <= 0.35;
      avoidable_failures += nearby && !r.success ? 1 : 0;
      avoidable_jumps += nearby && r.success && jump > 0.35 ? 1 : 0;
      if (!r.success) continue;
      ++ok;
      jumps.push_back(jump);
      big += jump > 0.35 ? 1 : 0;
    }
    std::printf("| %s | %.1f | %.4f | %.4f | %.3f | %d | %.1f | %d | %d | %.1f | %.1f |\n", m.name,
                100.0 * ok / truths.size(), percentile(jumps, 0.5), percentile(jumps, 0.95), percentile(jumps, 1.0), big,
                100.0 * (ok - big) / truths.size(), avoidable_failures,
                avoidable_jumps, percentile(cpu, 0.5) * 1e6, percentile(cpu, 0.95) * 1e6);
  }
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

  random_seed_quality(robot, 1000);
  chain_quality(robot, "uniform within the limits", random_configurations(robot, 1000, 0.0, 31));
  chain_quality(robot, "with a joint within 10 deg of a limit", near_limit_configurations(robot, 1000, 41));
  return 0;
}
