freecover_add_test(robot robot_model)
freecover_add_test(robot ik)
