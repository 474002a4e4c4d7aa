target_sources(freecover PRIVATE mesh.cpp mesh_index.cpp)
