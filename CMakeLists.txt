cmake_minimum_required(VERSION 3.21)

# The version lives in pyproject.toml only; scikit-build-core hands it to us, and a
# plain CMake build reads it from there.
if(DEFINED SKBUILD_PROJECT_VERSION)
  set(FREECOVER_VERSION ${SKBUILD_PROJECT_VERSION})
else()
  file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _version_line REGEX "^version = ")
  string(REGEX REPLACE "^version = \"([0-9.]+)\".*" "\\1" FREECOVER_VERSION "${_version_line}")
endif()

project(freecover VERSION ${FREECOVER_VERSION} LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)  # CGAL warns without one
endif()
set(CMAKE_POLICY_DEFAULT_CMP0167 NEW)  # CGAL's FindBoost warning under CMake 4

if(SKBUILD)
  set(_default_python ON)
  set(_default_tests OFF)
else()
  set(_default_python OFF)
  set(_default_tests ${PROJECT_IS_TOP_LEVEL})
endif()
option(FREECOVER_PYTHON "Build the pybind11 module freecover_cpp._core" ${_default_python})
option(FREECOVER_TESTS "Build the GoogleTest suite" ${_default_tests})
option(FREECOVER_BENCH "Build the C++ benchmarks in bench/" OFF)
option(FREECOVER_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(FREECOVER_UNITY "Compile the core one translation unit per area (faster full builds; OFF for quick one-file rebuilds)" ON)

set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(FREECOVER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/freecoverDependencies.cmake)
add_subdirectory(cpp)

if(FREECOVER_PYTHON)
  add_subdirectory(cpp/bindings)
endif()

if(FREECOVER_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(FREECOVER_BENCH)
  add_subdirectory(bench)
endif()

if(NOT SKBUILD)
  include(cmake/freecoverInstall.cmake)
endif()
