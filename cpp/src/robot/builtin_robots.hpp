#pragma once
// The robot models shipped with freecover, embedded in the library at build time.

#include <string>
#include <vector>

namespace freecover::detail {

struct BuiltinRobot {
  std::string name;
  std::string urdf;  ///< the text of data/robots/<name>.urdf
  std::string base_link;
  std::string tip_link;
  std::vector<double> acceleration;  ///< rad/s^2 per joint (not a URDF field)
  std::vector<double> jerk;          ///< rad/s^3 per joint (not a URDF field)
};

/// Every builtin model (generated from builtin_robots.cpp.in by CMake).
const std::vector<BuiltinRobot>& builtin_robots();

}  // namespace freecover::detail
