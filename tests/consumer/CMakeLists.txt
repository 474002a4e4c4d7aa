# A downstream project: proves that an installed freecover is found and linked.
cmake_minimum_required(VERSION 3.21)
project(freecover_consumer LANGUAGES CXX)
set(CMAKE_POLICY_DEFAULT_CMP0167 NEW)
find_package(freecover CONFIG REQUIRED)
add_executable(freecover_consumer main.cpp)
target_link_libraries(freecover_consumer PRIVATE freecover::freecover)
