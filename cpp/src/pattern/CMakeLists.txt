target_sources(freecover PRIVATE
  cell_domain.cpp
  raster.cpp
  spiral.cpp
  pattern_planner.cpp)
