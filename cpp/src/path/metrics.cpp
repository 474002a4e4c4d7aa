#include <freecover/error.hpp>
#include <freecover/path/metrics.hpp>
#include "geometry/angle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>

namespace freecover {
namespace {

using detail::degrees;

// Linear rows of the TCP's geometric Jacobian (3xN, base frame): the tip's, plus omega x r for the
// lever r from the tip origin to the TCP.
Eigen::Matrix<double, 3, Eigen::Dynamic> tcp_linear_jacobian(const RobotModel& robot, const Eigen::Isometry3d& tool,
                                                              const Eigen::VectorXd& q) {
  Eigen::Isometry3d tip;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac;
  robot.fk_and_jacobian(q, tip, jac);
  const Eigen::Vector3d lever = tip.linear() * tool.translation();
  Eigen::Matrix<double, 3, Eigen::Dynamic> linear = jac.topRows<3>();
  for (Eigen::Index j = 0; j < jac.cols(); ++j) linear.col(j) -= lever.cross(jac.block<3, 1>(3, j));
  return linear;
}

// TCP velocity and acceleration at one state: v = J dq, a = J ddq + (dJ/dt) dq, where dJ/dt is the
// central difference of J along the motion.
void tcp_motion(const RobotModel& robot, const Eigen::Isometry3d& tool, const Eigen::VectorXd& q,
                const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq, Eigen::Vector3d& velocity,
                Eigen::Vector3d& acceleration) {
  const auto jac = tcp_linear_jacobian(robot, tool, q);
  velocity = jac * dq;
  acceleration = jac * ddq;
  const double rate = dq.cwiseAbs().maxCoeff();
  if (rate > 0) {
    const double h = 1e-6 / rate;  // s: moves every joint by at most 1e-6 rad
    const auto ahead = tcp_linear_jacobian(robot, tool, q + h * dq);
    const auto behind = tcp_linear_jacobian(robot, tool, q - h * dq);
    acceleration += (ahead - behind) * dq / (2 * h);
  }
}

// Time average of a sampled non-negative quantity (trapezoid rule).
double time_average(const std::vector<double>& time, const std::vector<double>& value) {
  if (time.size() < 2 || time.back() <= time.front()) return value.empty() ? 0.0 : value.front();
  double area = 0;
  for (size_t s = 1; s < time.size(); ++s) area += 0.5 * (value[s] + value[s - 1]) * (time[s] - time[s - 1]);
  return area / (time.back() - time.front());
}

// Distance from p to the polyline, or nullopt-like NaN when the nearest point is one of its two ends
// (p lies beyond the polyline, where the distance says nothing about the spacing).
double interior_distance(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = std::numeric_limits<double>::infinity();
  bool at_end = true;
  const size_t segments = line.size() - 1;
  for (size_t s = 0; s < segments; ++s) {
    const Eigen::Vector3d d = line[s + 1] - line[s];
    const double length2 = d.squaredNorm();
    const double t = length2 > 0 ? std::clamp((p - line[s]).dot(d) / length2, 0.0, 1.0) : 0.0;
    const double distance = (line[s] + t * d - p).norm();
    if (distance < best) {
      best = distance;
      at_end = (s == 0 && t <= 1e-12) || (s + 1 == segments && t >= 1.0 - 1e-12);
    }
  }
  return at_end ? std::numeric_limits<double>::quiet_NaN() : best;
}

void pass_spacing(const std::vector<Waypoint>& waypoints, PlanMetrics& metrics) {
  std::vector<std::vector<Eigen::Vector3d>> passes;  // consecutive runs of one pass id
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (waypoints[i].off_part) continue;  // an overshoot past the part's edge says nothing about the spacing
    if (passes.empty() || waypoints[i].pass != waypoints[i - 1].pass) passes.emplace_back();
    passes.back().push_back(waypoints[i].point);
  }
  std::vector<double> spacing;
  for (size_t k = 0; k + 1 < passes.size(); ++k) {
    if (passes[k + 1].size() < 2) continue;
    for (const Eigen::Vector3d& h : passes[k]) {
      const double d = interior_distance(h, passes[k + 1]);
      if (!std::isnan(d)) spacing.push_back(d);
    }
  }
  if (spacing.empty()) return;
  double sum = 0, sum2 = 0;
  for (double d : spacing) sum += d;
  const double mean = sum / spacing.size();
  for (double d : spacing) sum2 += (d - mean) * (d - mean);
  metrics.pass_spacing_mean = mean;
  metrics.pass_spacing_cv = mean > 0 ? std::sqrt(sum2 / spacing.size()) / mean : 0.0;
}

}  // namespace

PlanMetrics compute_metrics(const RobotModel& robot, const Eigen::Isometry3d& tool, const std::vector<Waypoint>& waypoints,
                            const PathResult& path, const Trajectory& trajectory) {
  if (path.psi.size() > waypoints.size())
    throw InvalidInputError("compute_metrics: the path has " + std::to_string(path.psi.size()) +
                            " waypoints, more than the " + std::to_string(waypoints.size()) + " given");
  const Eigen::Index samples = static_cast<Eigen::Index>(trajectory.time.size());
  if (trajectory.q.rows() != samples || trajectory.dq.rows() != samples || trajectory.ddq.rows() != samples ||
      (samples > 0 && trajectory.q.cols() != robot.dof()))
    throw InvalidInputError("compute_metrics: the trajectory's q, dq, ddq must have one row per sample and " +
                            std::to_string(robot.dof()) + " columns");

  PlanMetrics metrics;
  for (double psi : path.psi) {
    metrics.max_psi_deg = std::max(metrics.max_psi_deg, degrees(psi));
    metrics.avg_psi_deg += degrees(psi) / path.psi.size();
  }
  pass_spacing(waypoints, metrics);
  if (samples == 0) return metrics;

  const JointLimits& limits = robot.limits();
  std::vector<double> speed(samples), accel(samples);
  metrics.min_joint_limit_margin = std::numeric_limits<double>::infinity();
  for (Eigen::Index s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = trajectory.q.row(s).transpose();
    const Eigen::VectorXd dq = trajectory.dq.row(s).transpose();
    Eigen::Vector3d v, a;
    tcp_motion(robot, tool, q, dq, trajectory.ddq.row(s).transpose(), v, a);
    speed[s] = v.norm();
    accel[s] = a.norm();
    metrics.peak_joint_velocity_fraction =
        std::max(metrics.peak_joint_velocity_fraction, dq.cwiseAbs().cwiseQuotient(limits.velocity).maxCoeff());
    metrics.min_joint_limit_margin = std::min(
        {metrics.min_joint_limit_margin, (q - limits.lower).minCoeff(), (limits.upper - q).minCoeff()});
  }
  metrics.max_speed_cm_s = 100.0 * *std::max_element(speed.begin(), speed.end());
  metrics.avg_speed_cm_s = 100.0 * time_average(trajectory.time, speed);
  metrics.avg_accel_cm_s2 = 100.0 * time_average(trajectory.time, accel);
  metrics.exec_time_min = trajectory.duration() / 60.0;
  const std::vector<char> painted = painted_samples(trajectory);
  for (size_t s = 0; s < trajectory.psi.size(); ++s) {
    const double psi = trajectory.psi[s];
    if (!std::isfinite(psi)) {
      ++metrics.samples_off_surface;
      continue;
    }
    double& worst = painted[s] ? metrics.max_psi_samples_deg : metrics.max_psi_spray_off_deg;
    worst = std::max(worst, degrees(psi));
  }
  metrics.spot_within_5pct_on_pass = trajectory.within_5pct_on_pass;
  metrics.spot_min_on_pass_m_s = trajectory.min_on_pass;
  return metrics;
}

Eigen::MatrixXd spray_spot_path(const RobotModel& robot, const Eigen::Isometry3d& tool, const Trajectory& trajectory,
                                double offset) {
  Eigen::MatrixXd out = trajectory.spot;
  const SpotFunction standoff = standoff_spot(offset);
  for (Eigen::Index k = 0; k < out.rows(); ++k)
    if (!out.row(k).allFinite())
      out.row(k) = standoff(robot.fk(trajectory.q.row(k).transpose()) * tool)->point.transpose();
  return out;
}

std::vector<int> cells_missed_by_spot(const std::vector<UvCell>& cells, const Eigen::MatrixXd& spot,
                                      const std::vector<int>& spray, double radius) {
  if (!(std::isfinite(radius) && radius > 0))
    throw InvalidInputError("cells_missed_by_spot: radius must be > 0 m, got " + std::to_string(radius));
  if (spot.rows() != static_cast<Eigen::Index>(spray.size()) || (spot.rows() > 0 && spot.cols() != 3))
    throw InvalidInputError("cells_missed_by_spot: the spot path needs 3 columns and one row per spray flag");
  // The cell centres in buckets of `radius`: a segment looks only at the buckets its box, widened by the
  // radius, overlaps.
  const auto bucket_of = [radius](const Eigen::Vector3d& p) -> Eigen::Vector3i {
    return (p / radius).array().floor().cast<int>();
  };
  const auto key = [](const Eigen::Vector3i& b) {
    return (static_cast<std::int64_t>(b.x()) * 73856093) ^ (static_cast<std::int64_t>(b.y()) * 19349663) ^
           (static_cast<std::int64_t>(b.z()) * 83492791);
  };
  std::unordered_map<std::int64_t, std::vector<int>> buckets;
  for (std::size_t i = 0; i < cells.size(); ++i) buckets[key(bucket_of(cells[i].point))].push_back(static_cast<int>(i));
  std::vector<char> covered(cells.size(), 0);
  const auto sprays = [&](Eigen::Index k) {
    return k < spot.rows() && spray[static_cast<std::size_t>(k)] != 0 && spot.row(k).allFinite();
  };
  const double r2 = radius * radius * (1.0 + 1e-9);
  for (Eigen::Index k = 0; k < spot.rows(); ++k) {
    if (!sprays(k)) continue;
    const Eigen::Vector3d a = spot.row(k).transpose();
    const Eigen::Vector3d b = sprays(k + 1) ? Eigen::Vector3d(spot.row(k + 1).transpose()) : a;
    const Eigen::Vector3d ab = b - a;
    const Eigen::Vector3i lo = bucket_of(a.cwiseMin(b).array() - radius), hi = bucket_of(a.cwiseMax(b).array() + radius);
    for (int x = lo.x(); x <= hi.x(); ++x)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int z = lo.z(); z <= hi.z(); ++z) {
          const auto found = buckets.find(key(Eigen::Vector3i(x, y, z)));
          if (found == buckets.end()) continue;
          for (int i : found->second) {
            if (covered[i]) continue;
            const Eigen::Vector3d& p = cells[i].point;
            const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
            covered[i] = (a + t * ab - p).squaredNorm() <= r2;
          }
        }
  }
  std::vector<int> out;
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (!covered[i]) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace freecover
