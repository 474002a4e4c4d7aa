target_sources(freecover PRIVATE
  guide_curve.cpp
  mesh_topology.cpp
  section_arc_length.cpp
  sections.cpp
  smoothing.cpp
  uv_faces.cpp
  uv_grid.cpp
  uv_map.cpp)
