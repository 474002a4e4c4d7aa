find_package(GTest REQUIRED)
include(GoogleTest)

# freecover_add_test(<area> <name>): tests/cpp/<area>/<name>_test.cpp as one executable. Every test
# uses one precompiled header (test_pch.hpp: parsing gtest, Eigen and the public headers was most of
# each test's compile time), built with the first test and reused by the others, which REUSE_FROM
# allows because all of them are compiled alike.
function(freecover_add_test area name)
  set(target ${area}_${name}_test)
  add_executable(${target} ${name}_test.cpp)
  target_link_libraries(${target} PRIVATE freecover::freecover GTest::gtest_main)
  # Tests may use the private dependencies (an independent DH model, CGAL meshes) directly.
  target_link_libraries(${target} PRIVATE freecover_kdl)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_compile_definitions(${target} PRIVATE FREECOVER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  get_property(pch_target GLOBAL PROPERTY FREECOVER_TEST_PCH_TARGET)
  if(pch_target)
    target_precompile_headers(${target} REUSE_FROM ${pch_target})
  else()
    target_precompile_headers(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp/test_pch.hpp)
    set_property(GLOBAL PROPERTY FREECOVER_TEST_PCH_TARGET ${target})
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(area IN ITEMS geometry surface robot feasibility pattern path collision coat planner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
