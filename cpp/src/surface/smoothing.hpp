#pragma once
// Scan noise taken out of the geometry the uv map measures (private to surface/).
//
// Why: a scan's vertices jitter along the normal by a fraction of a millimetre, a sizeable slope at
// the scale of its 1-3 mm edges. The uv map measures that geometry: an arc length along a section
// picks up the zig-zag (it grows by about slope^2 / 2, a few per cent, and the excess piles up along
// the section), the section planes of a SoTR follow the zig-zag of U, and face normals that lean by
// degrees decide the fold tests and the type diagnostics. So the map is measured on a copy of the
// mesh smoothed at a scale below the cell, with the same vertices and faces, and its per-vertex uv
// is then used on the true mesh, whose geometry (cell centres, normals) stays as scanned.
//
// How: Taubin's lambda|mu smoothing (G. Taubin, "A signal processing approach to fair surface
// design", SIGGRAPH 1995): a shrinking umbrella step and an expanding one, so curved surfaces keep
// their size. Each step moves a vertex only along its normal: a tangential move would shift the
// point whose uv the vertex carries (on an irregular triangulation, by up to a third of an edge).
// The topology does not change, so the uv of vertex i on the copy is the uv of vertex i on the mesh.
// The filter works in edge units; the number of steps is set so that it reaches `scale` metres:
// about (scale / h)^2 pairs for a median edge h, none on a mesh coarser than `scale` (a CAD mesh
// whose facets are the shape).
#include "surface/mesh_topology.hpp"

#include <freecover/geometry/mesh.hpp>

namespace freecover::surface_detail {

/// Median length of the faces' first edges, m (0 for no faces).
double median_edge_length(const Vertices& vertices, const Faces& faces);

/// The smoothed copy of `vertices` (same rows), or the vertices themselves when the mesh is coarser
/// than `scale` (m). Boundary vertices are smoothed as curves, not along the surface normal: a part's
/// edge often lies in a plane that S_f puts C_0 or U in, and a step along a jittering normal would
/// lift it off that plane; the curve's own umbrella vector keeps a planar edge planar.
Vertices smoothed_for_measuring(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                                double scale);

}  // namespace freecover::surface_detail
