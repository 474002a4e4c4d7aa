#pragma once
/// The spray spot: where the tool axis (TCP z, the approach a) meets the surface.

#include <freecover/geometry/mesh_index.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <optional>

namespace freecover {

struct Spot {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();     ///< m, base frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit surface normal b toward the tool, base frame
  double distance = 0.0;                               ///< m, TCP to point along the tool axis
};

/// Where the axis of a TCP pose (base frame) meets the surface, or nullopt where it misses.
using SpotFunction = std::function<std::optional<Spot>(const Eigen::Isometry3d& tcp)>;

/// The first face of `mesh` (base frame) hit by the ray from the TCP along its z axis within
/// max_distance (m); normal = normal_sign * the face normal. The mesh must outlive the function.
SpotFunction mesh_spot(const MeshIndex& mesh, int normal_sign, double max_distance);

/// The point `offset` (m) along the tool axis with normal -z: the spot on an ideal surface at the standoff.
SpotFunction standoff_spot(double offset);

/// Angle between the tool axis a and -b at the spot, rad.
double spot_tilt(const Eigen::Isometry3d& tcp, const Spot& spot);

}  // namespace freecover
