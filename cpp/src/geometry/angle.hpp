#pragma once
// Angles and planar turns, shared by every stage.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace freecover::detail {

constexpr double kPi = 3.14159265358979323846;

/// deg: the angle rad in degrees.
constexpr double degrees(double rad) { return rad * (180.0 / kPi); }

/// rad: the angle deg in radians.
constexpr double radians(double deg) { return deg * (kPi / 180.0); }

/// rad in [0, pi]: the angle between a and b (any lengths but zero), accurate near 0 and pi.
inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// The z component of a x b in the plane: |a| |b| sin of the turn from a to b (positive counter-clockwise).
inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace freecover::detail
