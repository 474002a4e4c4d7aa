freecover_add_test(path path_planner)
freecover_add_test(path trajectory_timer)
freecover_add_test(path metrics)
freecover_add_test(path overshoot)
