freecover_add_test(surface uv_map)
freecover_add_test(surface uv_grid)
freecover_add_test(surface mesh_topology)
freecover_add_test(surface noise)
