target_sources(freecover PRIVATE
  path_planner.cpp
  trajectory_timer.cpp
  rest_spline.cpp
  metrics.cpp
  overshoot.cpp)
