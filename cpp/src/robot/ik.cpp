// Damped least squares IK (Levenberg-Marquardt with adaptive damping). Each iteration solves the
// task step dq = J^T (J J^T + lambda I)^-1 e, adds a pull toward the seed projected onto the null
// space of J (a redundant arm then settles on the solution nearest the seed), locks joints that sit
// at a limit and are pushed beyond it, shortens the step to kMaxJointStep and clamps the result to
// the limits. A trial step is kept only if it lowers |e|^2; otherwise lambda grows and the step is
// retried. The pull starts once the tolerances are met; from then on a step is also kept while
// within kRefineSlack of them, and a rejected one shortens the pull instead. A descent that fails
// with joints pinned at a limit is restarted (IkOptions::restarts) from the seed with those joints
// at mid-range: the arm then reaches around the limit instead of into it.
#include "freecover/robot/ik.hpp"
#include "geometry/angle.hpp"

#include "robot/checks.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace freecover {

namespace {

constexpr double kInitialDamping = 1e-3;   // m^2: lambda, in units of J J^T
constexpr double kMinDamping = 1e-12;
constexpr double kMaxDamping = 1e6;        // beyond this the steps vanish: a local minimum
constexpr double kMaxJointStep = 0.5;      // rad: the longest joint move one trial step may make
constexpr double kSeedPullGain = 0.5;      // fraction of the null-space distance to the seed closed per step
constexpr double kSeedPullTolerance = 1e-5;  // rad: a smaller pull counts as settled
constexpr double kMinPullScale = 1e-3;       // a pull shortened further makes no headway
constexpr double kProjectionDamping = 1e-9;  // regularises the null-space projector near singularities
// Once a solution is found, a step toward the seed may leave the tolerances by this factor: the
// null space is curved, and the next step's task part corrects the second-order error.
constexpr double kRefineSlack = 1e3;
// IkOptions::stall_steps accepted steps lowering |e|^2 by less than this factor together are a stall.
// (Descents that succeed can creep for 20 iterations at 2-4 % per accepted step, sliding along a joint
// limit, before they converge: measured on vase/arr3 and wavy_panel-reg-upright of the corpus.)
constexpr double kStallShrink = 0.99;
using detail::degrees;
using detail::kPi;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Task error e (m, rad) and its Jacobian de/dq at one configuration: a step dq should satisfy
// jacobian * dq = error. For ToolZCone the last row is the inequality "angle beyond the cone <= 0".
struct TaskState {
  Eigen::VectorXd error;
  Eigen::MatrixXd jacobian;
  bool cone_row = false;
  double position_error = 0;     // m
  double orientation_error = 0;  // rad
  double cost() const {
    if (!cone_row) return error.squaredNorm();
    const Eigen::Index equalities = error.size() - 1;
    return error.head(equalities).squaredNorm() + std::pow(std::max(error[equalities], 0.0), 2);
  }
};

class IkProblem {
 public:
  IkProblem(const RobotModel& robot, const Eigen::Isometry3d& target, const IkOptions& options)
      : robot_(robot), target_(target), options_(options) {}

  /// Within `slack` times the tolerances.
  bool within(const TaskState& s, double slack = 1.0) const {
    return s.position_error <= slack * options_.position_tolerance &&
           s.orientation_error <= slack * options_.orientation_tolerance;
  }

  void evaluate(const Eigen::VectorXd& q, TaskState& s) const {
    robot_.fk_and_jacobian(q, tip_, tip_jacobian_);
    const Eigen::Isometry3d tcp = tip_ * options_.tool;
    const Eigen::Vector3d lever = tcp.translation() - tip_.translation();
    const auto angular = tip_jacobian_.bottomRows<3>();
    const Eigen::MatrixXd linear = tip_jacobian_.topRows<3>() - skew(lever) * angular;  // v + w x lever
    const Eigen::Vector3d position_error = target_.translation() - tcp.translation();
    s.position_error = position_error.norm();
    s.cone_row = false;
    const int n = robot_.dof();

    if (options_.mode == IkMode::Full) {
      const Eigen::AngleAxisd rotation(target_.linear() * tcp.linear().transpose());
      s.orientation_error = rotation.angle();
      s.error.resize(6);
      s.error << position_error, rotation.angle() * rotation.axis();
      s.jacobian.resize(6, n);
      s.jacobian << linear, angular;
      return;
    }
    // Only the tool z axis matters; rotating about `normal` turns z toward the target's z.
    const Eigen::Vector3d z = tcp.linear().col(2);
    const Eigen::Vector3d target_z = target_.linear().col(2);
    const Eigen::Vector3d normal = z.cross(target_z);
    const double angle = std::atan2(normal.norm(), z.dot(target_z));
    const Eigen::Vector3d x = tcp.linear().col(0);
    const Eigen::Vector3d axis = normal.norm() > 1e-12 ? Eigen::Vector3d(normal.normalized()) : x;  // any, if aligned

    if (options_.mode == IkMode::ToolZCone && options_.cone_angle > 0) {
      // One row: the angle beyond the cone; d(angle)/dq = -axis^T J_w. (At cone_angle 0 the angle
      // is not differentiable at the solution, so that case takes the FreeToolZ rows below.)
      const double excess = angle - options_.cone_angle;
      s.orientation_error = std::max(excess, 0.0);
      s.cone_row = true;
      s.error.resize(4);
      s.error << position_error, excess;
      s.jacobian.resize(4, n);
      s.jacobian << linear, axis.transpose() * angular;
      return;
    }
    // Two rows: the rotation turning z onto the target's z, along the tool x and y axes (rotation
    // about z is free).
    const Eigen::Vector3d y = tcp.linear().col(1);
    const Eigen::Vector3d rotation = angle * axis;
    s.orientation_error = angle;
    s.error.resize(5);
    s.error << position_error, x.dot(rotation), y.dot(rotation);
    s.jacobian.resize(5, n);
    s.jacobian << linear, x.transpose() * angular, y.transpose() * angular;
  }

 private:
  const RobotModel& robot_;
  const Eigen::Isometry3d& target_;
  const IkOptions& options_;
  // Scratch for evaluate(); an IkProblem lives inside one solve_ik call.
  mutable Eigen::Isometry3d tip_;
  mutable Eigen::Matrix<double, 6, Eigen::Dynamic> tip_jacobian_;
};

struct Step {
  Eigen::VectorXd dq;
  double seed_pull = 0;  // rad, norm of the null-space part at full gain
};

// The damped least squares step for jacobian * dq = error plus `pull_scale` times the null-space
// pull toward `home`. Joints at a limit that the step would push beyond are locked (their column
// zeroed) and the step recomputed.
Step damped_step(Eigen::MatrixXd jacobian, const Eigen::VectorXd& error, const Eigen::VectorXd& q,
                 const Eigen::VectorXd& home, double damping, double pull_scale, const JointLimits& limits) {
  // At most 6 task rows: the rows x rows matrices live on the stack (this is the IK's inner loop).
  using Square = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  const Eigen::Index rows = jacobian.rows();
  const Eigen::Index n = jacobian.cols();
  const Square identity = Square::Identity(rows, rows);
  Eigen::Array<bool, Eigen::Dynamic, 1> locked = Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(n, false);
  Step step;
  for (;;) {
    const Square jjt = jacobian * jacobian.transpose();
    step.dq = jacobian.transpose() * (jjt + damping * identity).llt().solve(error);
    if (pull_scale > 0) {  // 0 until the task is met: no pull, and its projection is not needed
      const Eigen::VectorXd pull = locked.select(0.0, kSeedPullGain * (home - q));
      const Eigen::VectorXd null_pull =
          pull - jacobian.transpose() * (jjt + kProjectionDamping * identity).llt().solve(jacobian * pull);
      step.seed_pull = null_pull.norm();
      step.dq += pull_scale * null_pull;
    }
    bool newly_locked = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool pushed_out = (q[i] <= limits.lower[i] && step.dq[i] < 0) || (q[i] >= limits.upper[i] && step.dq[i] > 0);
      if (!locked[i] && pushed_out) {
        locked[i] = true;
        jacobian.col(i).setZero();
        newly_locked = true;
      }
    }
    if (!newly_locked) return step;
  }
}

// The cone row of ToolZCone is an inequality: left out when the step without it ends inside the
// cone (to first order), kept (and met with equality, on the boundary) otherwise.
Step compute_step(const TaskState& s, const Eigen::VectorXd& q, const Eigen::VectorXd& home, double damping,
                  double pull_scale, const JointLimits& limits) {
  const Eigen::Index last = s.error.size() - 1;
  if (s.cone_row) {
    Step inside = damped_step(s.jacobian.topRows(last), s.error.head(last), q, home, damping, pull_scale, limits);
    if (s.error[last] - s.jacobian.row(last).dot(inside.dq) <= 0) return inside;
  }
  return damped_step(s.jacobian, s.error, q, home, damping, pull_scale, limits);
}

// dq shortened (keeping its direction) to at most kMaxJointStep per joint: far from the target the
// linearisation says little, and a long step only lands the arm on its joint limits.
Eigen::VectorXd capped(const Eigen::VectorXd& dq) {
  const double largest = dq.cwiseAbs().maxCoeff();
  return largest > kMaxJointStep ? Eigen::VectorXd(dq * (kMaxJointStep / largest)) : dq;
}

std::string format_errors(const TaskState& s, int iterations) {
  char text[160];
  std::snprintf(text, sizeof text, "position error %.3g mm, orientation error %.3g deg after %d iterations",
                s.position_error * 1e3, degrees(s.orientation_error), iterations);
  return text;
}

// Why the iteration stopped short: the joints held at a limit (the usual cause), else the errors.
std::string failure_reason(const RobotModel& robot, const Eigen::VectorXd& q, const TaskState& s, int iterations,
                           bool stuck) {
  const JointLimits& limits = robot.limits();
  std::string at_limit;
  for (int i = 0; i < robot.dof(); ++i) {
    const char* side = q[i] <= limits.lower[i] ? "lower" : q[i] >= limits.upper[i] ? "upper" : nullptr;
    if (side) at_limit += (at_limit.empty() ? "" : ", ") + robot.joint_names()[i] + " at its " + side + " limit";
  }
  if (!at_limit.empty()) return "joint limits: " + at_limit + "; " + format_errors(s, iterations);
  return std::string(stuck ? "did not converge (local minimum): " : "did not converge: ") + format_errors(s, iterations);
}

void check_pose(const Eigen::Isometry3d& pose, const char* what) {
  if (!pose.matrix().allFinite()) throw InvalidInputError(std::string(what) + " has non-finite entries");
  const Eigen::Matrix3d r = pose.linear();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0)
    throw InvalidInputError(std::string(what) + " rotation part is not a rotation matrix");
}

void check_options(const IkOptions& options) {
  check_pose(options.tool, "IK tool");
  if (options.max_iterations < 1)
    throw InvalidInputError("IK max_iterations must be >= 1, got " + std::to_string(options.max_iterations));
  if (options.restarts < 0)
    throw InvalidInputError("IK restarts must be >= 0, got " + std::to_string(options.restarts));
  if (options.stall_steps < 0)
    throw InvalidInputError("IK stall_steps must be >= 0, got " + std::to_string(options.stall_steps));
  if (!(options.position_tolerance > 0) || !(options.orientation_tolerance > 0))
    throw InvalidInputError("IK position_tolerance and orientation_tolerance must be > 0");
  if (options.mode == IkMode::ToolZCone && !(options.cone_angle >= 0 && options.cone_angle <= kPi))
    throw InvalidInputError("IK cone_angle must be in [0, pi] rad, got " + std::to_string(options.cone_angle));
}

// Records `cost` (after an accepted step) in `costs`; true when the last `steps` accepted steps together
// lowered it by less than kStallShrink (steps 0: never).
bool stalled(std::vector<double>& costs, double cost, int steps) {
  costs.push_back(cost);
  const std::size_t n = costs.size();
  return steps > 0 && n > static_cast<std::size_t>(steps) && cost > kStallShrink * costs[n - 1 - steps];
}

struct Descent {
  Eigen::VectorXd q;
  TaskState state;
  bool found = false;  // q meets the tolerances
  bool stuck = false;  // the damping grew without bound: a local minimum
  int iterations = 0;
};

// The damped least squares iteration from `start`, with the null-space pull toward `home` once the
// task is solved.
Descent descend(const IkProblem& problem, const JointLimits& limits, const Eigen::VectorXd& start,
                const Eigen::VectorXd& home, int max_iterations, int stall_steps) {
  Eigen::VectorXd q = start;
  TaskState current, trial;
  problem.evaluate(q, current);
  double damping = kInitialDamping;
  // The pull toward the seed starts once the task is solved: before, its second-order effects
  // would only slow the descent, whose minimum-norm steps already stay near the seed.
  double pull_scale = 0.0;
  bool stuck = false;
  bool found = false;  // some iterate met the tolerances: now only the pull toward the seed remains
  Eigen::VectorXd solution;
  TaskState solution_state;
  std::vector<double> accepted_costs{current.cost()};  // |e|^2 after each accepted step, while unsolved
  int iteration = 0;
  for (; iteration < max_iterations; ++iteration) {
    if (problem.within(current)) {
      if (!found) pull_scale = 1.0;
      found = true;
      solution = q;
      solution_state = current;
    }
    const Step step = compute_step(current, q, home, damping, pull_scale, limits);
    if (problem.within(current) && step.seed_pull <= kSeedPullTolerance) break;
    const Eigen::VectorXd q_trial = (q + capped(step.dq)).cwiseMax(limits.lower).cwiseMin(limits.upper);
    problem.evaluate(q_trial, trial);
    if (trial.cost() < current.cost() || (found && problem.within(trial, kRefineSlack))) {
      q = q_trial;
      std::swap(current, trial);
      damping = std::max(damping * 0.1, kMinDamping);
      if (found) pull_scale = std::min(pull_scale * 2, 1.0);
      if (!found && !problem.within(current) && stalled(accepted_costs, current.cost(), stall_steps)) {
        stuck = true;
        break;
      }
    } else if (found) {  // the pull went too far along the curved solution set: shorten it
      pull_scale *= 0.25;
      if (pull_scale < kMinPullScale) break;
    } else {
      damping *= 10;
      if (damping > kMaxDamping) {
        stuck = true;
        break;
      }
    }
  }
  if (found && !problem.within(current)) {  // out of iterations while refining: the last solution
    q = solution;
    current = solution_state;
  }

  return {q, current, found, stuck, iteration};
}

// Where to start again after a descent from `start` ended at `failed`: `start` with the joints that
// `failed` pins at a limit moved to mid-range, so the arm reaches the target around them, not
// through them. Deterministic; the other joints keep their values in `start` (from the seed).
Eigen::VectorXd restart_point(const Eigen::VectorXd& start, const Eigen::VectorXd& failed, const JointLimits& limits) {
  Eigen::VectorXd next = start;
  for (Eigen::Index i = 0; i < start.size(); ++i)
    if ((failed[i] <= limits.lower[i] || failed[i] >= limits.upper[i]) && std::isfinite(limits.upper[i] - limits.lower[i]))
      next[i] = 0.5 * (limits.lower[i] + limits.upper[i]);
  return next;
}

}  // namespace

IkResult solve_ik(const RobotModel& robot, const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                  const IkOptions& options) {
  detail::check_joint_vector(seed, robot.dof(), "IK seed");
  check_pose(target, "IK target");
  check_options(options);
  if (options.posture.size() != 0) detail::check_joint_vector(options.posture, robot.dof(), "IK posture");

  const JointLimits& limits = robot.limits();
  const Eigen::VectorXd home = seed.cwiseMax(limits.lower).cwiseMin(limits.upper);
  const Eigen::VectorXd pull =
      options.posture.size() != 0 ? Eigen::VectorXd(options.posture.cwiseMax(limits.lower).cwiseMin(limits.upper)) : home;
  const IkProblem problem(robot, target, options);
  Descent best = descend(problem, limits, home, pull, options.max_iterations, options.stall_steps);
  int iterations = best.iterations;
  Eigen::VectorXd failed = best.q, start = home;
  for (int attempt = 0; attempt < options.restarts && !best.found; ++attempt) {
    const Eigen::VectorXd next = restart_point(start, failed, limits);
    if (next == start) break;  // no joint pinned: a local minimum that a restart would only repeat
    start = next;
    const Descent again = descend(problem, limits, start, pull, options.max_iterations, options.stall_steps);
    iterations += again.iterations;
    failed = again.q;
    if (again.found) best = again;
  }

  IkResult result;
  result.q = best.q;
  result.success = best.found;
  result.position_error = best.state.position_error;
  result.orientation_error = best.state.orientation_error;
  result.iterations = iterations;
  if (!result.success) result.reason = failure_reason(robot, best.q, best.state, iterations, best.stuck);
  return result;
}

}  // namespace freecover
