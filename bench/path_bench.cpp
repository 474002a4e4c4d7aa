// Stage D timing: plan_path (eq. 17 poses, IK, eq. 18 checks, Algorithm 3), time_trajectory and
// compute_metrics on analytic rasters of example size (a few hundred to ~1500 waypoints).
#include <freecover/path/metrics.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/path/trajectory_timer.hpp>

#include "../tests/cpp/path/synthetic_paths.hpp"
#include "bench_util.hpp"

#include <cstdio>
#include <string>

namespace {

using namespace freecover;

struct Case {
  std::string name;
  std::vector<Waypoint> waypoints;
  Eigen::VectorXd start;
};

void report(const char* what, const bench::Stats& s) {
  std::printf("  %-16s median %8.2f ms   p95 %8.2f ms\n", what, 1e3 * s.median, 1e3 * s.p95);
}

}  // namespace

int main() {
  const RobotModel robot = RobotModel::builtin("panda");
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  PathOptions path_options;
  path_options.tool = tool;
  TimingOptions timing;
  timing.tool = tool;

  const std::vector<Case> cases = {
      {"table 10 passes, 1 cm", testing::raster(testing::table_at(0.10), 0.20, 0.0, 0.03, 10, 0.01), testing::panda_ready()},
      {"table 14 passes, 5 mm", testing::raster(testing::table_at(0.10), 0.25, 0.0, 0.03, 14, 0.005), testing::panda_ready()},
      {"cylinder 8 passes, 1 cm", testing::raster(testing::cylinder_at(0.65, 0.25), 0.15, 0.75, 0.03, 8, 0.01),
       testing::panda_facing_wall()},
      // J7 reaches its limit at waypoint 48, where the roll-free retry takes over.
      {"arc around the base, J7 at its limit", testing::arc_around_base(1.4), testing::panda_j7_near_limit()},
  };
  const int repeats = 11;
  for (const Case& c : cases) {
    const PathResult path = plan_path(robot, c.waypoints, c.start, path_options);
    std::printf("%s: %zu waypoints, feasible %s, singularities found %d fixed %d\n", c.name.c_str(), c.waypoints.size(),
                path.feasible ? "yes" : "no", path.singularities_found, path.singularities_fixed);
    if (!path.feasible) {
      std::printf("  %s\n", path.reason.c_str());
      continue;
    }
    const Trajectory trajectory = time_trajectory(robot, path.joints, {}, timing);
    const PlanMetrics metrics = compute_metrics(robot, tool, c.waypoints, path, trajectory);
    std::printf("  trajectory %.1f s, %zu samples, %zu slowdowns; avg speed %.1f cm/s, peak |dq|/dq_max %.2f\n",
                trajectory.duration(), trajectory.time.size(), trajectory.slowdowns.size(), metrics.avg_speed_cm_s,
                metrics.peak_joint_velocity_fraction);
    for (size_t k = 0; k < trajectory.slowdowns.size() && k < 3; ++k) {
      const Slowdown& s = trajectory.slowdowns[k];
      std::printf("  slowdown waypoints %d-%d: %.1f cm/s (%s)\n", s.from_waypoint, s.to_waypoint, 100 * s.speed,
                  s.limit.c_str());
    }
    report("plan_path", bench::time_per_call([&](int) { plan_path(robot, c.waypoints, c.start, path_options); }, repeats, 1));
    report("time_trajectory", bench::time_per_call([&](int) { time_trajectory(robot, path.joints, {}, timing); }, repeats, 1));
    report("compute_metrics",
           bench::time_per_call([&](int) { compute_metrics(robot, tool, c.waypoints, path, trajectory); }, repeats, 1));
    report("stage D total", bench::time_per_call(
                                [&](int) {
                                  const PathResult p = plan_path(robot, c.waypoints, c.start, path_options);
                                  const Trajectory t = time_trajectory(robot, p.joints, {}, timing);
                                  compute_metrics(robot, tool, c.waypoints, p, t);
                                },
                                repeats, 1));
  }
  return 0;
}
