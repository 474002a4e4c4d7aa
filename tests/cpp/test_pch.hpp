// Precompiled once for every GoogleTest executable (tests/cpp/CMakeLists.txt): parsing gtest, Eigen
// and the public headers was most of each test file's compile time.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <freecover/error.hpp>
#include <freecover/geometry/mesh.hpp>
#include <freecover/path/path_planner.hpp>
#include <freecover/robot/robot_model.hpp>
#include <freecover/surface/uv_grid.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>
