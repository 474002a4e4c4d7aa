target_sources(freecover PRIVATE shapes.cpp urdf_bodies.cpp link_anchors.cpp collision_world.cpp)
