#include <freecover/error.hpp>
#include "geometry/angle.hpp"
#include <freecover/path/metrics.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "path/synthetic_paths.hpp"

namespace freecover {
namespace {

using testing::cylinder_at;
using testing::panda_ready;
using testing::raster;
using testing::table_at;

using freecover::detail::kPi;

Eigen::Isometry3d nozzle() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.10);
  return tool;
}

struct Planned {
  std::vector<Waypoint> waypoints;
  PathResult path;
  Trajectory trajectory;
};

Planned plan_table(int passes, double speed) {
  const RobotModel robot = RobotModel::builtin("panda");
  Planned p;
  p.waypoints = raster(table_at(0.10), 0.20, 0.0, 0.03, passes, 0.01);
  PathOptions o;
  o.tool = nozzle();
  p.path = plan_path(robot, p.waypoints, panda_ready(), o);
  EXPECT_TRUE(p.path.feasible) << p.path.reason;
  TimingOptions t;
  t.tool = nozzle();
  t.speed = speed;
  t.sample_period = 0.005;
  p.trajectory = time_trajectory(robot, p.path.joints, {}, t);
  return p;
}

TEST(ComputeMetrics, PsiIsReportedInDegrees) {
  const RobotModel robot = RobotModel::builtin("panda");
  PathResult path;
  path.psi = {0.0, 0.1, 0.2};
  const std::vector<Waypoint> w(3);
  const PlanMetrics m = compute_metrics(robot, nozzle(), w, path, Trajectory{});
  EXPECT_NEAR(m.max_psi_deg, 0.2 * 180 / kPi, 1e-12);
  EXPECT_NEAR(m.avg_psi_deg, 0.1 * 180 / kPi, 1e-12);
  EXPECT_EQ(m.exec_time_min, 0.0);
}

TEST(ComputeMetrics, TcpSpeedAndAccelerationMatchFiniteDifferencesOfFk) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Planned p = plan_table(1, 0.05);
  const Trajectory& tr = p.trajectory;
  const PlanMetrics m = compute_metrics(robot, nozzle(), p.waypoints, p.path, tr);

  std::vector<Eigen::Vector3d> x;
  for (Eigen::Index s = 0; s < tr.q.rows(); ++s) x.push_back((robot.fk(tr.q.row(s).transpose()) * nozzle()).translation());
  double length = 0, max_speed = 0, accel_area = 0;
  for (size_t s = 1; s < x.size(); ++s) {
    const double dt = tr.time[s] - tr.time[s - 1];
    length += (x[s] - x[s - 1]).norm();
    max_speed = std::max(max_speed, (x[s] - x[s - 1]).norm() / dt);
    if (s + 1 < x.size() && std::abs(tr.time[s + 1] - tr.time[s] - dt) < 1e-12)
      accel_area += (x[s + 1] - 2 * x[s] + x[s - 1]).norm() / dt;  // |a| dt
  }
  EXPECT_NEAR(m.avg_speed_cm_s, 100 * length / tr.duration(), 0.01 * m.avg_speed_cm_s);
  EXPECT_NEAR(m.avg_speed_cm_s, 5.0, 0.1);  // a 40 cm line at 5 cm/s, no slowdowns
  EXPECT_NEAR(m.max_speed_cm_s, 100 * max_speed, 0.01 * m.max_speed_cm_s);
  EXPECT_GE(m.max_speed_cm_s, m.avg_speed_cm_s);
  EXPECT_NEAR(m.avg_accel_cm_s2, 100 * accel_area / tr.duration(), 0.05 * m.avg_accel_cm_s2);
  EXPECT_DOUBLE_EQ(m.exec_time_min, tr.duration() / 60.0);
}

TEST(ComputeMetrics, JointVelocityFractionAndLimitMargin) {
  const RobotModel robot = RobotModel::builtin("panda");
  const Planned p = plan_table(2, 0.10);
  const Trajectory& tr = p.trajectory;
  const PlanMetrics m = compute_metrics(robot, nozzle(), p.waypoints, p.path, tr);
  const JointLimits& lim = robot.limits();
  double fraction = 0, margin = 1e9;
  for (Eigen::Index s = 0; s < tr.q.rows(); ++s)
    for (int j = 0; j < robot.dof(); ++j) {
      fraction = std::max(fraction, std::abs(tr.dq(s, j)) / lim.velocity[j]);
      margin = std::min({margin, tr.q(s, j) - lim.lower[j], lim.upper[j] - tr.q(s, j)});
    }
  EXPECT_DOUBLE_EQ(m.peak_joint_velocity_fraction, fraction);
  EXPECT_DOUBLE_EQ(m.min_joint_limit_margin, margin);
  EXPECT_GT(m.peak_joint_velocity_fraction, 0.0);
  EXPECT_LE(m.peak_joint_velocity_fraction, 1.0 + 1e-9);
  EXPECT_GT(m.min_joint_limit_margin, 0.0);
}

TEST(ComputeMetrics, SampleTiltIsThePaintedSamplesAndTheSprayOffsApart) {
  // The samples' tilt as the timer measured it, the largest ones set on the last segment: judged while
  // they spray, whatever the waypoints are (a run-out over the part paints as its pass does); reported
  // apart once the spray is off there (no paint); left out where the axis misses the part.
  const RobotModel robot = RobotModel::builtin("panda");
  Planned p = plan_table(1, 0.10);
  Trajectory& tr = p.trajectory;
  const double last_segment = tr.waypoint_time[tr.waypoint_time.size() - 2];
  double on_part = 0;
  for (size_t s = 0; s < tr.psi.size(); ++s) {
    if (tr.time[s] > last_segment) tr.psi[s] = 0.5;  // 28.6 deg
    else if (std::isfinite(tr.psi[s])) on_part = std::max(on_part, tr.psi[s]);
  }
  p.waypoints.back().off_part = true;  // a flag on the waypoints changes nothing
  PlanMetrics m = compute_metrics(robot, nozzle(), p.waypoints, p.path, tr);
  EXPECT_NEAR(m.max_psi_samples_deg, 0.5 * 180 / kPi, 1e-9);
  EXPECT_EQ(m.max_psi_spray_off_deg, 0.0);
  for (size_t s = 0; s < tr.psi.size(); ++s)
    if (tr.time[s] > last_segment) tr.spray[s] = 0;
  m = compute_metrics(robot, nozzle(), p.waypoints, p.path, tr);
  EXPECT_NEAR(m.max_psi_samples_deg, on_part * 180 / kPi, 1e-9);
  EXPECT_LT(m.max_psi_samples_deg, 10.0);
  EXPECT_NEAR(m.max_psi_spray_off_deg, 0.5 * 180 / kPi, 1e-9);
  const int missed = m.samples_off_surface;
  for (size_t s = 0; s < tr.psi.size(); ++s)
    if (tr.time[s] > last_segment) tr.psi[s] = tr.offset[s] = std::numeric_limits<double>::quiet_NaN();
  m = compute_metrics(robot, nozzle(), p.waypoints, p.path, tr);
  EXPECT_EQ(m.max_psi_spray_off_deg, 0.0);
  EXPECT_GT(m.samples_off_surface, missed);
}

TEST(ComputeMetrics, PassSpacingOnAPlaneAndACylinder) {
  const RobotModel robot = RobotModel::builtin("panda");
  for (double spacing : {0.03, 0.05}) {
    const std::vector<Waypoint> plane = raster(table_at(0.10), 0.20, 0.0, spacing, 5, 0.01);
    const std::vector<Waypoint> cylinder = raster(cylinder_at(0.65, 0.25), 0.15, 0.75, spacing, 5, 0.01);
    for (const auto* w : {&plane, &cylinder}) {
      const PlanMetrics m = compute_metrics(robot, nozzle(), *w, PathResult{}, Trajectory{});
      EXPECT_NEAR(m.pass_spacing_mean, spacing, 0.03 * spacing);
      EXPECT_LT(m.pass_spacing_cv, 0.05);
    }
  }
  const std::vector<Waypoint> one_pass = raster(table_at(0.10), 0.20, 0.0, 0.03, 1, 0.01);
  EXPECT_EQ(compute_metrics(robot, nozzle(), one_pass, PathResult{}, Trajectory{}).pass_spacing_mean, 0.0);
}

TEST(ComputeMetrics, UnevenPassesRaiseTheSpread) {
  const RobotModel robot = RobotModel::builtin("panda");
  std::vector<Waypoint> w = raster(table_at(0.10), 0.20, 0.0, 0.03, 4, 0.01);
  for (Waypoint& p : w)
    if (p.pass == 3) p.point.x() += 0.02;  // the last pass 2 cm too far out
  const PlanMetrics m = compute_metrics(robot, nozzle(), w, PathResult{}, Trajectory{});
  EXPECT_GT(m.pass_spacing_cv, 0.2);
}

TEST(ComputeMetrics, MismatchedSizesAreRejected) {
  const RobotModel robot = RobotModel::builtin("panda");
  PathResult path;
  path.psi = {0.0, 0.0};
  EXPECT_THROW(compute_metrics(robot, nozzle(), std::vector<Waypoint>(1), path, Trajectory{}), InvalidInputError);
  Trajectory tr;
  tr.time = {0.0};
  tr.q = Eigen::MatrixXd::Zero(1, 3);
  tr.dq = tr.ddq = tr.q;
  EXPECT_THROW(compute_metrics(robot, nozzle(), {}, PathResult{}, tr), InvalidInputError);
}

TEST(CellsMissedBySpot, OnlyTheSprayingStretchesOfTheSpotsPathCover) {
  // The spot along x at 1 cm per sample from x = 0 to 0.20 m; the spray off over (0.10, 0.14) m and the
  // path broken (a NaN row) at x = 0.17 m; one sample spraying alone at x = 0.30 m.
  Trajectory t;
  std::vector<double> x;
  for (int k = 0; k <= 20; ++k) x.push_back(0.01 * k);
  x.push_back(0.30);
  t.spot.resize(static_cast<Eigen::Index>(x.size()), 3);
  for (std::size_t k = 0; k < x.size(); ++k) {
    t.spot.row(static_cast<Eigen::Index>(k)) << x[k], 0.0, 0.0;
    t.spray.push_back(x[k] > 0.10 + 1e-9 && x[k] < 0.14 - 1e-9 ? 0 : 1);
  }
  t.spot.row(17).setConstant(std::numeric_limits<double>::quiet_NaN());
  t.spray[20] = 0;  // so that the sample at x = 0.30 m sprays alone
  const double radius = 0.005;
  std::vector<UvCell> cells;
  const auto cell_at = [&](double cx, double cy) {
    UvCell c;
    c.point = Eigen::Vector3d(cx, cy, 0.0);
    cells.push_back(c);
  };
  cell_at(0.055, 0.0049);  // 0: between two spraying samples, within the radius of their chord
  cell_at(0.055, 0.0051);  // 1: just outside it
  cell_at(0.12, 0.0);      // 2: where the spray is off
  cell_at(0.17, 0.0);      // 3: where the path breaks (the samples around it spray)
  cell_at(0.30, 0.004);    // 4: beside the lone spraying sample: a point
  cell_at(0.145, 0.0);     // 5: from the first sample spraying again, within the radius
  EXPECT_EQ(cells_missed_by_spot(cells, t.spot, t.spray, radius), (std::vector<int>{1, 2, 3}));
  // 0.10 -> 0.14 and 0.16 -> 0.18 m are 2 cm gaps
  EXPECT_EQ(cells_missed_by_spot(cells, t.spot, t.spray, 0.02), std::vector<int>{});
  EXPECT_THROW(cells_missed_by_spot(cells, t.spot, t.spray, 0.0), InvalidInputError);
  t.spray.pop_back();
  EXPECT_THROW(cells_missed_by_spot(cells, t.spot, t.spray, radius), InvalidInputError);
}

TEST(SpraySpotPath, WhereTheAxisMissesThePartTheStandoffPointStandsIn) {
  const RobotModel robot = RobotModel::builtin("panda");
  Trajectory t;
  t.q = Eigen::MatrixXd(2, 7);
  t.q.row(0) = panda_ready().transpose();
  t.q.row(1) = panda_ready().transpose();
  t.spot = Eigen::MatrixXd::Constant(2, 3, std::numeric_limits<double>::quiet_NaN());
  t.spot.row(0) << 0.1, 0.2, 0.3;
  const Eigen::MatrixXd path = spray_spot_path(robot, nozzle(), t, 0.08);
  EXPECT_EQ(path.row(0), t.spot.row(0));
  const Eigen::Isometry3d tcp = robot.fk(panda_ready()) * nozzle();
  EXPECT_NEAR((path.row(1).transpose() - (tcp.translation() + 0.08 * tcp.linear().col(2))).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace freecover
