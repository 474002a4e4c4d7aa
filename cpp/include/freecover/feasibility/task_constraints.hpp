#pragma once
/// Paper Section IV-A: the joint-space task constraints (eqs. 13-16) for one joint vector.

#include <freecover/geometry/mesh_index.hpp>
#include <freecover/robot/robot_model.hpp>
#include <freecover/surface/uv_grid.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace freecover {

class CollisionWorld;

/// Default delta q of the J-cell lattice: 0.5 deg in rad (the paper's value).
constexpr double kDefaultJointStep = 0.5 * 3.14159265358979323846 / 180.0;

/// The coverage task: standoff d along the approach vector, tilt limit alpha.
struct TaskConstraints {
  double offset = 0.10;            ///< d, m: TCP to surface along the approach vector a (tool z)
  double max_angle = 0.1745;       ///< alpha, rad: angle between a and -b
  double offset_tolerance = 0.0;   ///< m, half-width of the accepted band |t - d|; 0 = derived_offset_tolerance()
};

/// Why a joint vector fails the constraints (or None).
enum class ConstraintViolation {
  None,
  JointLimits,   ///< q outside the robot's position limits
  NoSurfaceHit,  ///< the ray along a meets no surface within d + tolerance (too far, or beside the part)
  Offset,        ///< the first surface along a is nearer than d - tolerance
  Angle,         ///< the angle between a and -b at p' exceeds alpha
  OutsideGrid,   ///< p' maps to a uv point outside every grid cell
  Collision,     ///< some body pair is nearer than its threshold plus the collision margin (checked last)
};
const char* to_string(ConstraintViolation v);

/// Result of evaluating eq. 16 at one q.
struct ConstraintCheck {
  ConstraintViolation violation = ConstraintViolation::None;
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();  ///< TCP pose, base frame
  SurfacePoint hit;                  ///< p' on the mesh along a (mesh = world frame here)
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< uv of p', m
  int cell = -1;                     ///< uv-cell containing p'
  double angle = 0.0;                ///< rad, between a and -b
  bool ok() const { return violation == ConstraintViolation::None; }
};

/// Offset tolerance (m) tied to the joint step (rad): half of an upper bound on how far one step of a
/// single joint moves the TCP. A narrower band could be jumped over by one lattice step, which would
/// cut the discretised J-manifold into pieces that the continuous one does not have.
double derived_offset_tolerance(const RobotModel& robot, const Eigen::Isometry3d& tool, double joint_step);

/// Evaluates the joint-space task constraints. All geometry (mesh, grid) in the robot base frame.
/// The referenced robot, mesh and grid must outlive the evaluator.
class TaskConstraintEvaluator {
 public:
  /// `tool`: TCP in the tip frame (z = a). `normal_sign`: +1 if the mesh's winding normals face the tool.
  /// `joint_step` (rad) sets the offset band when task.offset_tolerance is 0. Throws InvalidInputError
  /// for a non-positive offset, an angle outside (0, pi/2), a negative tolerance or step, or normal_sign not +-1.
  TaskConstraintEvaluator(const RobotModel& robot, const Eigen::Isometry3d& tool, const MeshIndex& mesh,
                          const UvGrid& grid, int normal_sign, const TaskConstraints& task,
                          double joint_step = kDefaultJointStep);
  /// Checks joint limits, casts a ray along a from the TCP, checks |t - d| <= offset_tolerance(), the angle
  /// between a and -b at p' (b = normal_sign * face normal) and that p' lies in a grid cell.
  ConstraintCheck check(const Eigen::VectorXd& q) const;
  /// check(q) for a configuration on a straight line the search verifies, whose checked neighbours on it are
  /// `step` (rad, per joint) away: the collision margin covers that step instead of a whole lattice step.
  ConstraintCheck check(const Eigen::VectorXd& q, const Eigen::VectorXd& step) const;

  const TaskConstraints& task() const { return task_; }
  /// The band half-width in use, m.
  double offset_tolerance() const { return offset_tolerance_; }
  /// The joint step the tolerance was derived from, rad.
  double joint_step() const { return joint_step_; }
  const RobotModel& robot() const { return robot_; }
  const Eigen::Isometry3d& tool() const { return tool_; }
  const MeshIndex& mesh() const { return mesh_; }
  /// Checks `world` (nullptr = none; it must outlive the evaluator) in check(q) once every other constraint
  /// holds, with each pair's margin covering the motion to the neighbouring checked configurations
  /// (CollisionWorld::check_motion): one joint step in every joint at a node (a line from it checks its
  /// first point at most that far in any joint), the line's own step elsewhere, plus `curve` (rad, per
  /// joint: how far the timed trajectory may leave the straight lines) and CollisionWorld::segment_resolution,
  /// so that a configuration passing here is one the timed-trajectory check (check_segment) passes near.
  void set_collision_world(const CollisionWorld* world, const Eigen::VectorXd& curve = Eigen::VectorXd()) {
    collision_ = world;
    collision_curve_ = curve.size() == robot_.dof() ? Eigen::VectorXd(2 * curve.cwiseAbs())
                                                    : Eigen::VectorXd(Eigen::VectorXd::Zero(robot_.dof()));
  }
  const CollisionWorld* collision_world() const { return collision_; }
  const UvGrid& grid() const { return grid_; }
  int normal_sign() const { return normal_sign_; }

 private:
  const RobotModel& robot_;
  Eigen::Isometry3d tool_;
  const MeshIndex& mesh_;
  const UvGrid& grid_;
  int normal_sign_;
  TaskConstraints task_;
  double joint_step_;
  double offset_tolerance_;
  const CollisionWorld* collision_ = nullptr;
  Eigen::VectorXd collision_curve_;  // rad per joint: check_motion's share for the timed curve's departure
};

}  // namespace freecover
