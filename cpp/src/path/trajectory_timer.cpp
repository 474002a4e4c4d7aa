#include <freecover/error.hpp>
#include <freecover/path/trajectory_timer.hpp>

#include "path/rest_spline.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace freecover {
namespace {

constexpr double kMinSegmentTime = 1e-3;   // s: floor for segments where nothing moves
constexpr double kStretchMargin = 1.01;    // stretch 1% beyond the ratio so the iteration settles quickly
constexpr int kMaxStretchRounds = 60;      // then one uniform scaling of the whole trajectory finishes the job
constexpr double kSlowdownThreshold = 0.99;  // a segment below 99% of the requested speed is reported

void validate(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints, const TimingOptions& options) {
  if (joints.empty()) throw InvalidInputError("time_trajectory: the joint path is empty");
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].size() != robot.dof())
      throw InvalidInputError("time_trajectory: joints[" + std::to_string(i) + "] has " +
                              std::to_string(joints[i].size()) + " entries, the robot has " +
                              std::to_string(robot.dof()) + " joints");
    if (!joints[i].allFinite())
      throw InvalidInputError("time_trajectory: joints[" + std::to_string(i) + "] has non-finite entries");
  }
  if (!(options.speed > 0) || !std::isfinite(options.speed))
    throw InvalidInputError("time_trajectory: speed must be a positive number of m/s, got " +
                            std::to_string(options.speed));
  if (!(options.sample_period > 0) || !std::isfinite(options.sample_period))
    throw InvalidInputError("time_trajectory: sample_period must be a positive number of s, got " +
                            std::to_string(options.sample_period));
}

// How far a segment exceeds the limits, as the factor by which its duration must grow: time
// scaling by s divides velocity by s, acceleration by s^2 and jerk by s^3.
struct Excess {
  double ratio = 0.0;
  std::string limit;  // "velocity J3", ...
};

Excess segment_excess(const detail::SegmentPeaks& peaks, const JointLimits& limits) {
  Excess worst;
  auto consider = [&](double ratio, const char* quantity, int joint) {
    if (ratio > worst.ratio) worst = {ratio, std::string(quantity) + " J" + std::to_string(joint + 1)};
  };
  for (int j = 0; j < peaks.velocity.size(); ++j) {
    // An unlimited quantity (infinite limit) gives ratio 0.
    consider(peaks.velocity[j] / limits.velocity[j], "velocity", j);
    consider(std::sqrt(peaks.acceleration[j] / limits.acceleration[j]), "acceleration", j);
    consider(std::cbrt(peaks.jerk[j] / limits.jerk[j]), "jerk", j);
  }
  return worst;
}

std::vector<double> knot_times(const std::vector<double>& durations) {
  std::vector<double> t(durations.size() + 1, 0.0);
  for (size_t k = 0; k < durations.size(); ++k) t[k + 1] = t[k] + durations[k];
  return t;
}

Eigen::MatrixXd stacked(const std::vector<Eigen::VectorXd>& joints) {
  Eigen::MatrixXd values(static_cast<Eigen::Index>(joints.size()), joints.front().size());
  for (size_t i = 0; i < joints.size(); ++i) values.row(static_cast<Eigen::Index>(i)) = joints[i].transpose();
  return values;
}

// Merges consecutive slowed segments into runs. A segment is slowed when a joint limit lengthened
// it (limit_of names the limit) and its mean tool speed is below the threshold.
std::vector<Slowdown> find_slowdowns(const std::vector<double>& lengths, const std::vector<double>& durations,
                                     const std::vector<std::string>& limit_of, double speed) {
  std::vector<Slowdown> runs;
  const int segments = static_cast<int>(durations.size());
  for (int k = 0; k < segments;) {
    auto slowed = [&](int s) {
      return !limit_of[s].empty() && lengths[s] < kSlowdownThreshold * speed * durations[s];
    };
    if (!slowed(k)) {
      ++k;
      continue;
    }
    Slowdown run;
    run.from_waypoint = k;
    run.speed = lengths[k] / durations[k];
    run.limit = limit_of[k];
    for (; k < segments && slowed(k); ++k) {
      const double segment_speed = lengths[k] / durations[k];
      if (segment_speed < run.speed) {
        run.speed = segment_speed;
        run.limit = limit_of[k];
      }
    }
    run.to_waypoint = k;
    runs.push_back(run);
  }
  return runs;
}

Trajectory sample(const detail::RestSpline& spline, const std::vector<double>& waypoint_time, double period) {
  Trajectory out;
  const double duration = spline.duration();
  const long count = static_cast<long>(std::floor(duration / period + 1e-9)) + 1;
  for (long s = 0; s < count; ++s) out.time.push_back(s * period);
  // The last sample is the end of the motion exactly.
  if (duration - out.time.back() > 1e-9 * std::max(1.0, duration)) out.time.push_back(duration);
  else out.time.back() = duration;
  const Eigen::Index n = static_cast<Eigen::Index>(out.time.size());
  const int dof = spline.joints();
  out.q.resize(n, dof);
  out.dq.resize(n, dof);
  out.ddq.resize(n, dof);
  Eigen::VectorXd q(dof), dq(dof), ddq(dof);
  for (Eigen::Index s = 0; s < n; ++s) {
    spline.evaluate(out.time[s], q, dq, ddq);
    out.q.row(s) = q.transpose();
    out.dq.row(s) = dq.transpose();
    out.ddq.row(s) = ddq.transpose();
  }
  out.waypoint_time = waypoint_time;
  return out;
}

}  // namespace

Trajectory time_trajectory(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                           const TimingOptions& options) {
  validate(robot, joints, options);
  const JointLimits& limits = robot.limits();
  if (joints.size() == 1) {
    Trajectory still;
    still.time = {0.0};
    still.q = joints.front().transpose();
    still.dq = Eigen::MatrixXd::Zero(1, robot.dof());
    still.ddq = Eigen::MatrixXd::Zero(1, robot.dof());
    still.waypoint_time = {0.0};
    return still;
  }

  // Nominal durations: TCP path length over the speed, but never faster than the joint velocity
  // limits allow even along a straight joint line.
  const int segments = static_cast<int>(joints.size()) - 1;
  std::vector<double> lengths(segments), durations(segments);
  std::vector<std::string> limit_of(segments);
  Eigen::Vector3d previous = (robot.fk(joints[0]) * options.tool).translation();
  for (int k = 0; k < segments; ++k) {
    const Eigen::Vector3d next = (robot.fk(joints[k + 1]) * options.tool).translation();
    lengths[k] = (next - previous).norm();
    previous = next;
    const Eigen::VectorXd joint_time = (joints[k + 1] - joints[k]).cwiseAbs().cwiseQuotient(limits.velocity);
    Eigen::Index joint = 0;
    const double slowest_joint = joint_time.maxCoeff(&joint);
    durations[k] = std::max({lengths[k] / options.speed, slowest_joint, kMinSegmentTime});
    if (durations[k] == slowest_joint) limit_of[k] = "velocity J" + std::to_string(joint + 1);
  }

  const Eigen::MatrixXd values = stacked(joints);
  auto excesses = [&](const detail::RestSpline& spline) {
    std::vector<Excess> out(segments);
    for (int k = 0; k < segments; ++k) out[k] = segment_excess(spline.peaks(k), limits);
    return out;
  };

  // Stretch the offending segments until every one is within the limits. A stretch also relaxes
  // its neighbours (the spline is global), so a few rounds settle it.
  bool within = false;
  for (int round = 0; round < kMaxStretchRounds && !within; ++round) {
    const std::vector<Excess> excess = excesses(detail::RestSpline(knot_times(durations), values));
    within = true;
    for (int k = 0; k < segments; ++k) {
      if (excess[k].ratio <= 1.0) continue;
      within = false;
      durations[k] *= excess[k].ratio * kStretchMargin;
      limit_of[k] = excess[k].limit;
    }
  }
  if (!within) {
    // Uniform time scaling keeps the spline's shape exactly and scales every derivative, so one
    // factor is enough to bring the worst segment within its limits.
    const std::vector<Excess> excess = excesses(detail::RestSpline(knot_times(durations), values));
    const auto worst = std::max_element(excess.begin(), excess.end(),
                                        [](const Excess& a, const Excess& b) { return a.ratio < b.ratio; });
    if (worst->ratio > 1.0) {
      for (int k = 0; k < segments; ++k) {
        durations[k] *= worst->ratio * (1.0 + 1e-9);
        limit_of[k] = worst->limit;
      }
    }
  }

  const std::vector<double> waypoint_time = knot_times(durations);
  Trajectory out = sample(detail::RestSpline(waypoint_time, values), waypoint_time, options.sample_period);
  out.slowdowns = find_slowdowns(lengths, durations, limit_of, options.speed);
  return out;
}

}  // namespace freecover
