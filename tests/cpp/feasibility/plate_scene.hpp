#pragma once
// Test scenes for the feasibility area: a flat rectangular plate (an SoT surface) in front of a Panda.
#include <freecover/feasibility/feasibility_checker.hpp>
#include "geometry/angle.hpp"
#include <freecover/surface/uv_map.hpp>

#include <Eigen/Geometry>
#include <memory>

namespace freecover::test {

using freecover::detail::kPi;

/// The Panda's common "ready" configuration, rad.
inline Eigen::VectorXd ready_configuration() {
  Eigen::VectorXd q(7);
  q << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4;
  return q;
}

/// A spray nozzle 0.1 m along the flange z axis.
inline Eigen::Isometry3d nozzle() {
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 0.1);
  return tool;
}

/// A plate of nx x ny quads (two triangles each) in the xy-plane of `pose`, x in [0, length], y in
/// [-width/2, width/2], winding normal +z of `pose`.
inline void plate_mesh(const Eigen::Isometry3d& pose, double length, double width, int nx, int ny, Vertices& v,
                       Faces& f) {
  v.resize((nx + 1) * (ny + 1), 3);
  f.resize(2 * nx * ny, 3);
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      v.row(id(i, j)) = (pose * Eigen::Vector3d(length * i / nx, -width / 2 + width * j / ny, 0)).transpose();
  int t = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      f.row(t++) << id(i, j), id(i + 1, j), id(i + 1, j + 1);
      f.row(t++) << id(i, j), id(i + 1, j + 1), id(i, j + 1);
    }
}

/// Mesh, uv grid, robot and constraints of one plate, all in the robot base frame. Sweep (u) along
/// the plate's x, C_0 across it through its middle.
struct PlateScene {
  RobotModel robot = RobotModel::builtin("panda");
  Eigen::Isometry3d tool = nozzle();
  TaskConstraints task;
  std::unique_ptr<MeshIndex> mesh;
  std::unique_ptr<UvGrid> grid;
  std::unique_ptr<TaskConstraintEvaluator> constraints;

  /// `pose`: plate frame in the base frame (x along the plate, z = its normal toward the tool).
  PlateScene(const Eigen::Isometry3d& pose, double length, double width, double cell,
             double step = kDefaultJointStep) {
    task.offset = 0.10;
    task.max_angle = 10.0 * kPi / 180.0;
    Vertices v;
    Faces f;
    plate_mesh(pose, length, width, 8, 8, v, f);
    mesh = std::make_unique<MeshIndex>(v, f);
    // S_f: origin mid-plate, z along the plate's x (the sweep axis A), x along the plate normal.
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
    frame.linear().col(0) = pose.linear().col(2);
    frame.linear().col(2) = pose.linear().col(0);
    frame.linear().col(1) = frame.linear().col(2).cross(frame.linear().col(0));
    frame.translation() = pose * Eigen::Vector3d(length / 2, 0, 0);
    const UvMap map = build_uv_map(*mesh, SurfaceType::SoT, frame);
    grid = std::make_unique<UvGrid>(*mesh, map, cell, cell, +1);
    constraints = std::make_unique<TaskConstraintEvaluator>(robot, tool, *mesh, *grid, +1, task, step);
  }

  FeasibilityResult run(FeasibilityOptions options = {}, bool keep_chains = false, int start_cell = -1) const {
    return FeasibilityChecker(*constraints, robot, options).run(ready_configuration(), start_cell, keep_chains);
  }
};

/// A horizontal plate at height z (normal up), x from x0 over `length`, centred on y = 0.
inline Eigen::Isometry3d horizontal(double x0, double z) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x0, 0, z);
  return pose;
}

}  // namespace freecover::test
