find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# pybind11 adds -flto to Release modules unless this is defined. The hot code lives in the static
# library, which is not LTO-compiled anyway, so LTO over the thin binding units buys nothing and its
# link took minutes of the 2-core CI run.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)

pybind11_add_module(_core MODULE
  module.cpp
  bind_geometry.cpp
  bind_robot.cpp
  bind_surface.cpp
  bind_feasibility.cpp
  bind_pattern.cpp
  bind_path.cpp
  bind_collision.cpp
  bind_planner.cpp
  bind_coat.cpp)
target_link_libraries(_core PRIVATE freecover::freecover)
# The bindings are glue (conversions, argument checks): -O1 after Release's -O3 compiles them in 70 % of
# the time (bind_feasibility.cpp: 25 s of CPU against 36 s), and they were 44 % of the pip build.
target_compile_options(_core PRIVATE $<$<CONFIG:Release>:-O1>)
target_compile_definitions(_core PRIVATE FREECOVER_VERSION="${PROJECT_VERSION}")

if(SKBUILD)
  install(TARGETS _core DESTINATION freecover_cpp)
endif()
# In a plain CMake build, FREECOVER_CORE_DIR=<build>/cpp/bindings PYTHONPATH=python finds this _core.
