#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace freecover::detail {

/// rad in [0, pi]: the angle between a and b (any lengths but zero), accurate near 0 and pi.
inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace freecover::detail
