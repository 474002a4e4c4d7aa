include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(FREECOVER_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/freecover)

install(TARGETS freecover EXPORT freecoverTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY cpp/include/freecover DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/robots DESTINATION ${CMAKE_INSTALL_DATADIR}/freecover)
install(EXPORT freecoverTargets NAMESPACE freecover:: DESTINATION ${FREECOVER_CMAKE_DIR})

configure_package_config_file(cmake/freecoverConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/freecoverConfig.cmake
  INSTALL_DESTINATION ${FREECOVER_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/freecoverConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/freecoverConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/freecoverConfigVersion.cmake
  cmake/freecoverDependencies.cmake
  DESTINATION ${FREECOVER_CMAKE_DIR})
