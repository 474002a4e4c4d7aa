#pragma once
// Analytic coverage paths in front of the Panda for the path-area tests and benchmark: a raster on a
// vertical plane and on a vertical cylinder, both facing the robot base (normals toward the robot),
// on a table, and an arc around the base.

#include <freecover/pattern/pattern_planner.hpp>

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace freecover::testing {

/// The ready configuration of panda.md, rad.
inline Eigen::VectorXd panda_ready() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

/// A seed near the wall and cylinder paths below: the flange horizontal, pointing along +x.
inline Eigen::VectorXd panda_facing_wall() {
  Eigen::VectorXd q(7);
  q << 0.0, 0.0, 0.0, -1.2, 0.0, 2.77, 0.785;
  return q;
}

/// Tool down over the table in front of the base with J7 0.1 rad from its upper limit, rad.
inline Eigen::VectorXd panda_j7_near_limit() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 2.8;
  return q;
}

/// An arc of radius 0.5 m around the base on the table z = 0.10 from angle 0 to end_angle (rad,
/// counter-clockwise), waypoints 1 cm apart, each in its own cell, the tool facing down.
inline std::vector<Waypoint> arc_around_base(double end_angle) {
  std::vector<Waypoint> out;
  const int steps = static_cast<int>(std::lround(end_angle * 50));
  for (int i = 0; i <= steps; ++i) {
    const double theta = end_angle * i / steps;
    Waypoint w;
    w.cell = i;
    w.point = Eigen::Vector3d(0.5 * std::cos(theta), 0.5 * std::sin(theta), 0.10);
    w.normal = Eigen::Vector3d::UnitZ();
    out.push_back(w);
  }
  return out;
}

/// A boustrophedon raster in surface parameters (y, z): passes along y in [-y_half, y_half],
/// `passes` of them `spacing` apart in z from z0 upward, waypoints `step` apart; the waypoints of the
/// short climb between passes belong to the next pass. surface(y, z, point, normal) gives the
/// point and the unit normal toward the tool.
template <class Surface>
std::vector<Waypoint> raster(Surface surface, double y_half, double z0, double spacing, int passes, double step) {
  std::vector<Waypoint> out;
  const int along = static_cast<int>(std::lround(2 * y_half / step));
  const int climb = static_cast<int>(std::lround(spacing / step));
  for (int pass = 0; pass < passes; ++pass) {
    const double z = z0 + pass * spacing;
    for (int c = (pass == 0 ? climb : 1); c < climb; ++c) {  // climb from the previous pass
      Waypoint w;
      w.pass = pass;
      surface(pass % 2 == 0 ? -y_half : y_half, z - spacing + c * step, w.point, w.normal);
      out.push_back(w);
    }
    for (int s = 0; s <= along; ++s) {
      const double y = -y_half + s * step;
      Waypoint w;
      w.pass = pass;
      surface(pass % 2 == 0 ? y : -y, z, w.point, w.normal);
      out.push_back(w);
    }
  }
  for (size_t i = 0; i < out.size(); ++i) out[i].cell = static_cast<int>(i);
  return out;
}

/// The wall x = x0, normal -x (toward the base); (y, z) are world y and z.
inline auto wall_at(double x0) {
  return [x0](double y, double z, Eigen::Vector3d& point, Eigen::Vector3d& normal) {
    point = Eigen::Vector3d(x0, y, z);
    normal = -Eigen::Vector3d::UnitX();
  };
}

/// The vertical cylinder of radius r around the line (x0 + r, 0, z), the side facing the base;
/// y is arc length from its line nearest the base, z is world z.
inline auto cylinder_at(double x0, double r) {
  return [x0, r](double y, double z, Eigen::Vector3d& point, Eigen::Vector3d& normal) {
    const double phi = y / r;
    normal = Eigen::Vector3d(-std::cos(phi), std::sin(phi), 0.0);
    point = Eigen::Vector3d(x0 + r, 0.0, z) + r * normal;
  };
}

/// The table z = z0, normal +z (the tool above it); y is world y, z maps to world x = 0.3 + z.
inline auto table_at(double z0) {
  return [z0](double y, double z, Eigen::Vector3d& point, Eigen::Vector3d& normal) {
    point = Eigen::Vector3d(0.3 + z, y, z0);
    normal = Eigen::Vector3d::UnitZ();
  };
}

}  // namespace freecover::testing
