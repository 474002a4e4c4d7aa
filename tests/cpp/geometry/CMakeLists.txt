freecover_add_test(geometry mesh)
freecover_add_test(geometry mesh_index)
# The index test checks its answers against CGAL's own AABB-tree queries.
target_link_libraries(geometry_mesh_index_test PRIVATE CGAL::CGAL)
