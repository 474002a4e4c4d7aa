#include "freecover/feasibility/task_constraints.hpp"

#include "freecover/collision/collision_world.hpp"
#include "freecover/error.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace freecover {

namespace {

constexpr double kHalfPi = 1.57079632679489661923;

/// The limits' midpoint, or 0 for an unbounded joint: a valid configuration to measure the chain at.
Eigen::VectorXd mid_configuration(const RobotModel& robot) {
  const JointLimits& lim = robot.limits();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.dof());
  for (int i = 0; i < robot.dof(); ++i)
    if (std::isfinite(lim.lower[i]) && std::isfinite(lim.upper[i])) q[i] = 0.5 * (lim.lower[i] + lim.upper[i]);
  return q;
}

}  // namespace

const char* to_string(ConstraintViolation v) {
  switch (v) {
    case ConstraintViolation::None: return "none";
    case ConstraintViolation::JointLimits: return "joint_limits";
    case ConstraintViolation::NoSurfaceHit: return "no_surface_hit";
    case ConstraintViolation::Offset: return "offset";
    case ConstraintViolation::Angle: return "angle";
    case ConstraintViolation::OutsideGrid: return "outside_grid";
    case ConstraintViolation::Collision: return "collision";
  }
  return "unknown";
}

double derived_offset_tolerance(const RobotModel& robot, const Eigen::Isometry3d& tool, double joint_step) {
  // The distance between consecutive joint origins does not change with q for revolute joints, so their
  // sum from the first joint to the TCP bounds every joint's lever arm about the TCP.
  const std::vector<Eigen::Isometry3d> frames = robot.joint_frames(mid_configuration(robot));
  const Eigen::Vector3d tcp = (frames.back() * tool).translation();
  double lever = 0.0;
  for (size_t i = 0; i + 1 < frames.size(); ++i)
    lever += (frames[i + 1].translation() - frames[i].translation()).norm();
  lever += (tcp - frames.back().translation()).norm();
  return 0.5 * joint_step * lever;
}

TaskConstraintEvaluator::TaskConstraintEvaluator(const RobotModel& robot, const Eigen::Isometry3d& tool,
                                                 const MeshIndex& mesh, const UvGrid& grid, int normal_sign,
                                                 const TaskConstraints& task, double joint_step)
    : robot_(robot), tool_(tool), mesh_(mesh), grid_(grid), normal_sign_(normal_sign), task_(task),
      joint_step_(joint_step) {
  if (!(std::isfinite(task.offset) && task.offset > 0))
    throw InvalidInputError("task offset must be > 0 m, got " + std::to_string(task.offset));
  if (!(std::isfinite(task.max_angle) && task.max_angle > 0 && task.max_angle < kHalfPi))
    throw InvalidInputError("task max_angle must be in (0, pi/2) rad, got " + std::to_string(task.max_angle));
  if (!(std::isfinite(task.offset_tolerance) && task.offset_tolerance >= 0))
    throw InvalidInputError("task offset_tolerance must be >= 0 m, got " + std::to_string(task.offset_tolerance));
  if (!(std::isfinite(joint_step) && joint_step > 0))
    throw InvalidInputError("joint step must be > 0 rad, got " + std::to_string(joint_step));
  if (normal_sign != 1 && normal_sign != -1)
    throw InvalidInputError("normal_sign must be +1 or -1, got " + std::to_string(normal_sign));
  offset_tolerance_ =
      task.offset_tolerance > 0 ? task.offset_tolerance : derived_offset_tolerance(robot, tool, joint_step);
}

ConstraintCheck TaskConstraintEvaluator::check(const Eigen::VectorXd& q) const {
  return check(q, Eigen::VectorXd::Constant(q.size(), joint_step_));
}

ConstraintCheck TaskConstraintEvaluator::check(const Eigen::VectorXd& q, const Eigen::VectorXd& step) const {
  if (q.size() != robot_.dof() || step.size() != robot_.dof())
    throw InvalidInputError("joint vector must have " + std::to_string(robot_.dof()) + " entries, got " +
                            std::to_string(q.size()) + " (and a step of " + std::to_string(step.size()) + ")");
  ConstraintCheck c;
  if (!robot_.within_limits(q)) {
    c.violation = ConstraintViolation::JointLimits;
    return c;
  }
  c.tcp = robot_.fk(q) * tool_;
  const Eigen::Vector3d a = c.tcp.linear().col(2);
  // Eq. 13: p' is where the ray along a meets the surface; a nearer hit is an obstruction, not p'.
  const auto hit = mesh_.first_hit(c.tcp.translation(), a, task_.offset + offset_tolerance_);
  if (!hit) {
    c.violation = ConstraintViolation::NoSurfaceHit;
    return c;
  }
  c.hit = *hit;
  if (std::abs(hit->distance - task_.offset) > offset_tolerance_) {
    c.violation = ConstraintViolation::Offset;
    return c;
  }
  // Eq. 14 with the surface normal b at p' (interpolated over the face the ray hit), toward the tool.
  const Eigen::Vector3d b = normal_sign_ * mesh_.surface_normal(hit->face, hit->barycentric);
  c.angle = std::acos(std::clamp(-b.dot(a), -1.0, 1.0));
  if (c.angle > task_.max_angle) {
    c.violation = ConstraintViolation::Angle;
    return c;
  }
  c.uv = grid_.uv_of(hit->face, hit->barycentric);
  c.cell = grid_.cell_at(c.uv);
  if (c.cell < 0) c.violation = ConstraintViolation::OutsideGrid;
  else if (collision_ && collision_->collides_motion(q, step.cwiseAbs() + collision_curve_, CollisionWorld::segment_resolution()))
    c.violation = ConstraintViolation::Collision;
  return c;
}

}  // namespace freecover
