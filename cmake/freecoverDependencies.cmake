# Finds freecover's dependencies; used by the build and, installed, by freecoverConfig.cmake.
include(CMakeFindDependencyMacro)

find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(CGAL)
find_dependency(urdfdom)
find_dependency(orocos_kdl)
find_dependency(fcl CONFIG)  # collision checking (libfcl-dev); private, but the library is static

# orocos_kdl's config gives variables, not a target: wrap them in one.
if(NOT TARGET freecover_kdl)
  find_library(FREECOVER_KDL_LIBRARY NAMES orocos-kdl HINTS ${orocos_kdl_LIBRARY_DIRS} REQUIRED)
  add_library(freecover_kdl UNKNOWN IMPORTED)
  set_target_properties(freecover_kdl PROPERTIES
    IMPORTED_LOCATION "${FREECOVER_KDL_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${orocos_kdl_INCLUDE_DIRS}")
  target_link_libraries(freecover_kdl INTERFACE Eigen3::Eigen)
endif()
