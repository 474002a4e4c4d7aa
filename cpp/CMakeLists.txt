add_library(freecover STATIC)
add_library(freecover::freecover ALIAS freecover)
target_compile_features(freecover PUBLIC cxx_std_17)
target_include_directories(freecover PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(freecover PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(freecover
  PUBLIC Eigen3::Eigen
  PRIVATE CGAL::CGAL urdfdom::urdfdom_model freecover_kdl fcl)
target_compile_options(freecover PRIVATE -Wall -Wextra)

# Each area lists its own sources.
foreach(area IN ITEMS geometry surface robot feasibility pattern path collision coat)
  add_subdirectory(src/${area})
endforeach()
target_sources(freecover PRIVATE src/error.cpp src/planner.cpp src/config_io.cpp)

# Unity build, one translation unit per area folder: the CGAL, KDL and FCL headers are parsed once per
# area instead of once per file (files of one area share their namespace, so nothing leaks across areas).
if(FREECOVER_UNITY)
  set_target_properties(freecover PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  # GCC takes the included .cpp files for headers and warns of their anonymous-namespace members, which is
  # only a hazard for a header that several translation units include.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(freecover PRIVATE -Wno-subobject-linkage)
  endif()
  get_target_property(_freecover_sources freecover SOURCES)
  foreach(_source IN LISTS _freecover_sources)
    get_filename_component(_folder "${_source}" DIRECTORY)
    get_filename_component(_area "${_folder}" NAME)
    if(NOT _area STREQUAL "src")
      set_source_files_properties("${_source}" PROPERTIES UNITY_GROUP "${_area}")
    endif()
  endforeach()
endif()
