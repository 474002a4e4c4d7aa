# A cell controller's planning step in C++ only: built against an installed freecover.
cmake_minimum_required(VERSION 3.21)
project(freecover_cell_controller LANGUAGES CXX)
set(CMAKE_POLICY_DEFAULT_CMP0167 NEW)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(freecover CONFIG REQUIRED)  # also finds CGAL, whose mesh readers this program uses
add_executable(cell_controller main.cpp)
target_link_libraries(cell_controller PRIVATE freecover::freecover CGAL::CGAL)
