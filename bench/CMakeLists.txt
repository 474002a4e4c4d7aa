# C++ benchmarks (not tests): bench/<area>_bench.cpp, each a plain executable that prints medians.
# Build with -DFREECOVER_BENCH=ON; results are written to bench/results/<area>.md (see bench/README.md).
foreach(area IN ITEMS geometry surface robot feasibility pattern path collision planner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}_bench.cpp)
    add_executable(${area}_bench ${area}_bench.cpp)
    target_link_libraries(${area}_bench PRIVATE freecover::freecover)
    target_include_directories(${area}_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${area}_bench PRIVATE FREECOVER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()
# The analytic meshes (tests/cpp/surface/analytic_surfaces.hpp) use the private geometry/angle.hpp.
foreach(target IN ITEMS pattern_bench surface_bench)
  if(TARGET ${target})
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
  endif()
endforeach()
# surface_bench reads the bundled example meshes with CGAL's readers.
if(TARGET surface_bench)
  target_link_libraries(surface_bench PRIVATE CGAL::CGAL)
  target_compile_definitions(surface_bench PRIVATE
    FREECOVER_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/python/freecover_cpp/examples_data")
endif()
