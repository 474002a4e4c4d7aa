find_package(GTest REQUIRED)
include(GoogleTest)

# freecover_add_test(<area> <name>): tests/cpp/<area>/<name>_test.cpp as one executable.
function(freecover_add_test area name)
  set(target ${area}_${name}_test)
  add_executable(${target} ${name}_test.cpp)
  target_link_libraries(${target} PRIVATE freecover::freecover GTest::gtest_main)
  # Tests may use the private dependencies (an independent DH model, CGAL meshes) directly.
  target_link_libraries(${target} PRIVATE freecover_kdl)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_compile_definitions(${target} PRIVATE FREECOVER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(area IN ITEMS geometry surface robot feasibility pattern path collision coat planner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
