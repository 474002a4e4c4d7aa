freecover_add_test(surface uv_map)
freecover_add_test(surface uv_grid)
