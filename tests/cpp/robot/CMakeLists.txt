freecover_add_test(robot robot_model)
freecover_add_test(robot ik)
freecover_add_test(robot urdf_errors)
freecover_add_test(robot limits)
