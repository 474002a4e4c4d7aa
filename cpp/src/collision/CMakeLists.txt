target_sources(freecover PRIVATE shapes.cpp urdf_bodies.cpp link_anchors.cpp triangle_tree.cpp collision_world.cpp)
