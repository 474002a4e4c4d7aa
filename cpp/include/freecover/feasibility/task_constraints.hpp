#pragma once
/// Paper Section IV-A: the joint-space task constraints (eqs. 13-16) for one joint vector.

#include <freecover/geometry/mesh_index.hpp>
#include <freecover/robot/robot_model.hpp>
#include <freecover/surface/uv_grid.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace freecover {

/// The coverage task: standoff d along the approach vector, tilt limit alpha.
struct TaskConstraints {
  double offset = 0.10;            ///< d, m: TCP to surface along the approach vector a (tool z)
  double max_angle = 0.1745;       ///< alpha, rad: angle between a and -b
  double offset_tolerance = 0.0;   ///< m; 0 = derive from the joint step (see feasibility_checker.hpp)
};

/// Why a joint vector fails the constraints (or None).
enum class ConstraintViolation { None, JointLimits, NoSurfaceHit, Offset, Angle, OutsideGrid };
const char* to_string(ConstraintViolation v);

/// Result of evaluating eq. 16 at one q.
struct ConstraintCheck {
  ConstraintViolation violation = ConstraintViolation::None;
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();  ///< TCP pose, base frame
  SurfacePoint hit;                  ///< p' on the mesh along a (mesh = world frame here)
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< uv of p'
  int cell = -1;                     ///< uv-cell containing p'
  double angle = 0.0;                ///< rad, between a and -b
  bool ok() const { return violation == ConstraintViolation::None; }
};

/// Evaluates the joint-space task constraints. All geometry (mesh, grid) in the robot base frame.
class TaskConstraintEvaluator {
 public:
  TaskConstraintEvaluator(const RobotModel& robot, const Eigen::Isometry3d& tool, const MeshIndex& mesh,
                          const UvGrid& grid, int normal_sign, const TaskConstraints& task);
  /// Checks joint limits, casts a ray along a from the TCP, checks |t - d| <= tolerance and the angle.
  ConstraintCheck check(const Eigen::VectorXd& q) const;
  const TaskConstraints& task() const { return task_; }

 private:
  const RobotModel& robot_;
  Eigen::Isometry3d tool_;
  const MeshIndex& mesh_;
  const UvGrid& grid_;
  int normal_sign_;
  TaskConstraints task_;
};

}  // namespace freecover
