freecover_add_test(planner planner)
freecover_add_test(planner config_io)
