#pragma once
// Scan noise taken out of the geometry the uv map measures (private to surface/).
//
// Why: a scan's vertices jitter along the normal by a fraction of a millimetre, a sizeable slope at
// the scale of its 1-3 mm edges. The uv map measures that geometry: an arc length along a section
// picks up the zig-zag (it grows by about slope^2 / 2, a few per cent, and the excess piles up along
// the section), u = r phi of a SoR and u = s - rho Theta of a SoTR take the jitter of r and rho, the
// section planes of a SoTR follow the zig-zag of U, and face normals that lean by degrees decide the
// fold tests and the type diagnostics. So the map is measured on a copy of the mesh smoothed at a
// scale below the cell, with the same vertices and faces, and its per-vertex uv is then used on the
// true mesh, whose geometry (cell centres) stays as scanned.
//
// When: only on a noisy mesh. The noise is estimated from the mesh itself (see estimate_noise); a
// mesh whose vertices lie on a smooth surface (a CAD export, however fine) is measured as it is, so
// its sharp corners and its arc lengths stay exact and it pays nothing for the smoothing.
//
// The two scales of the smoothing:
// - Along the surface it works at `scale` (the cell, 1 cm): what varies over less than that is
//   noise to the uv map (a cell is the finest thing the plan resolves), what varies over more is the
//   part's shape and passes.
// - Across the surface it works at the noise: no vertex moves by more than kClampSigmas times the
//   estimated noise. Noise needs no more; a real feature (the sharp edge of a machined part, a
//   crease, a small step) would need more to be rounded, so it keeps its shape to within a few
//   sigma, the accuracy to which the scan knows it anyway.
// - At a crease (the normal turns by 60 deg or more from one vertex to the next) the two sides are
//   smoothed each on its own, and the vertices on the crease with each other: an umbrella step
//   averages a vertex with the neighbours whose normals are within 30 deg of its own only. Rounded
//   within the clamp, a 90 deg edge made every section across it 1-2 mm short at 0.1-0.5 mm of noise.
//   The vertices on the crease are then moved onto the line where planes fitted to the two smoothed
//   sides meet (the crease smoothed with itself alone kept most of its noise, and a section across a
//   90 deg edge is 1.4 times a crease vertex's offset along the bisector longer or shorter).
//
// How: Taubin's lambda|mu smoothing (G. Taubin, "A signal processing approach to fair surface
// design", SIGGRAPH 1995): a shrinking umbrella step and an expanding one, so curved surfaces keep
// their size. Each step moves a vertex only along its normal: a tangential move would shift the
// point whose uv the vertex carries (on an irregular triangulation, by up to a third of an edge).
// The topology does not change, so the uv of vertex i on the copy is the uv of vertex i on the mesh.
// The filter works in edge units; the number of steps is set so that it reaches `scale` metres:
// about (scale / h)^2 pairs for a median edge h, capped (kMaxPairs), none on a mesh coarser than
// `scale` (a CAD mesh whose facets are the shape).
#include "surface/mesh_topology.hpp"
#include "surface/sections.hpp"

#include <freecover/geometry/mesh.hpp>

namespace freecover::surface_detail {

/// Median length of the faces' first edges, m (0 for no faces).
double median_edge_length(const Vertices& vertices, const Faces& faces);

/// Standard deviation of the noise along the normals, m, estimated from the vertices: the robust
/// spread (1.4826 x median absolute value) of the umbrella height (the vertex's offset along its
/// normal from the mean of its one-ring) minus the mean umbrella height of its one-ring. A smooth
/// surface gives a smooth umbrella height (its curvature), so the difference keeps the noise only.
/// Looks at a sample of about 20,000 interior vertices spread over the mesh; 0 when there are none.
double estimate_noise(const Vertices& vertices, const Faces& faces, const MeshTopology& topology);

/// The vertices the uv map measures (same rows as the mesh's).
struct MeasuringVertices {
  Vertices vertices;
  bool smoothed = false;  ///< false: the mesh's own vertices (clean, or coarser than the scale)
  double noise = 0.0;     ///< the mesh's noise along the normals, m (estimate_noise), however fine the mesh
};

/// The smoothed copy of `vertices`, or the vertices themselves when the mesh is clean or coarser than
/// `scale` (m). Boundary vertices are smoothed as curves, not along the surface normal: a part's edge
/// often lies in a plane that S_f puts C_0 or U in, and a step along a jittering normal would lift it
/// off that plane; the curve's own umbrella vector keeps a planar edge planar.
MeasuringVertices smoothed_for_measuring(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                                         double scale);

/// A section polyline of a smoothed copy (the curve U of a SoTR) smoothed again as a curve at `scale`
/// (m): each point becomes a Gaussian-weighted local line fit (standard deviation scale / 2) of the
/// points within 1.5 `scale` along the curve, so that its direction, and the section planes taken
/// from it, hold at the cell scale. Corners (the curve turns by more than 30 deg between the chords
/// `scale` long before and after a point) are kept: the curve is smoothed piece by piece between
/// them. Same number of points, same faces.
Polyline smoothed_curve(const Polyline& curve, double scale);

}  // namespace freecover::surface_detail
