#pragma once
// A whole-pipeline job for the planner tests: a horizontal plate in front of the Panda, planned from
// the ready pose with a 0.1 m nozzle (SoT, sweep along the plate's x).
#include "feasibility/plate_scene.hpp"

#include <freecover/planner.hpp>

namespace freecover::test {

struct PlateJob {
  PlannerConfig config;
  Vertices vertices;
  Faces faces;
};

/// A plate `length` x `width` at height z, starting at x0, in its own mesh frame placed by mesh_pose.
inline PlateJob plate_job(double x0, double z, double length = 0.16, double width = 0.12, double cell = 0.02) {
  PlateJob job;
  plate_mesh(Eigen::Isometry3d::Identity(), length, width, 8, 8, job.vertices, job.faces);
  PlannerConfig& c = job.config;
  c.tool = nozzle();
  c.start = ready_configuration();
  c.mesh_pose.translation() = Eigen::Vector3d(x0, 0, z);
  c.surface_type = SurfaceType::SoT;
  // S_f in mesh coordinates: z along the plate's x (the sweep), x along its normal, origin at the
  // middle of the plate's first edge.
  c.surface_frame.linear().col(0) = Eigen::Vector3d::UnitZ();
  c.surface_frame.linear().col(2) = Eigen::Vector3d::UnitX();
  c.surface_frame.linear().col(1) = Eigen::Vector3d::UnitX().cross(Eigen::Vector3d::UnitZ());
  c.tool_side = ToolSide::Normals;
  c.du = c.dv = cell;
  c.pattern.spacing = 2 * cell;
  c.speed = 0.1;
  return job;
}

}  // namespace freecover::test
