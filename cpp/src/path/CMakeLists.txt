target_sources(freecover PRIVATE
  path_planner.cpp
  trajectory_timer.cpp
  spot.cpp
  joint_curve.cpp
  node_smoothing.cpp
  toppra.cpp
  time_law.cpp
  metrics.cpp
  overshoot.cpp)
