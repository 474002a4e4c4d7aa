# Embed data/robots/*.urdf into the library, so RobotModel::builtin() needs no data files at run time.
set(_robots ${PROJECT_SOURCE_DIR}/data/robots)
file(READ ${_robots}/panda.urdf FREECOVER_PANDA_URDF)
file(READ ${_robots}/panda_paper.urdf FREECOVER_PANDA_PAPER_URDF)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_robots}/panda.urdf ${_robots}/panda_paper.urdf)
configure_file(builtin_robots.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_robots.cpp @ONLY)

target_sources(freecover PRIVATE
  urdf_chain.cpp
  chain_kinematics.cpp
  robot_model.cpp
  ik.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_robots.cpp)
