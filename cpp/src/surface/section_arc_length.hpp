#pragma once
// Arc length along the section through every vertex, propagated over the mesh in O(n log n)
// (private to surface/). This replaces the paper's "stop the sweep at every vertex and section the
// whole mesh again" (O(n^2)) with a local rule that follows each section one triangle back:
//
//   In a face (c, a, b) where the section plane through c separates a from b, the plane meets the
//   edge ab at m, and the section through c runs straight from m to c inside the face. So
//   s(c) = s(m) + |c - m|, with s(m) interpolated linearly between s(a) and s(b); an edge lying in
//   c's plane gives s(c) = s(a) + |c - a| exactly.
//
// Vertices are settled Dijkstra-style (a min-heap on the candidate value) from where the sections
// start, so each one is settled after the two it depends on. The error of the linear interpolation
// is second order per face and does not grow along a section (s(m) is a convex combination).
#include "surface/mesh_topology.hpp"

#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <vector>

namespace freecover::surface_detail {

/// The family of section planes, one plane through each vertex.
struct SectionPlanes {
  /// Per vertex: unit normal of the section plane through it, pointing toward increasing sweep
  /// parameter (the plane through c is {x : normal[c] . (x - c) = 0}). A zero normal marks a vertex
  /// that lies on every section (a vertex on the axis of a surface of rotation).
  std::vector<Eigen::Vector3d> normal;
  /// Surface of rotation: the section through c is only the half of its plane on c's side of the z axis.
  bool half_planes = false;
};

struct ArcLengths {
  std::vector<double> value;  ///< per vertex, metres; NaN where no section from the start reaches
  int extrapolated = 0;       ///< vertices settled by the fallback rule (see SectionArcLength)
};

/// Propagates arc length along the sections of a mesh (vertices in S_f coordinates).
///
/// Direction: along a section, arc length grows along +direction * (face normal x plane normal).
/// Vertices that no face feeds (an extreme of the sweep parameter over its one-ring, e.g. a peak of
/// a wavy top edge where the section only touches the mesh) and vertices stuck in a dependency
/// cycle take s(c) = s(a) + direction * (c - a) . t_c from a settled neighbour a, t_c being the unit
/// section tangent at c: a first-order extrapolation along the section.
class SectionArcLength {
 public:
  /// `tolerance` (metres): a vertex nearer than this to a plane counts as lying in it.
  /// `tangent_passes` > 0: each straight piece m -> c counts with its length along the section tangent
  /// at c instead of its own length, the tangent being (vertex normal x plane normal) with the vertex
  /// normals averaged over the one-ring `tangent_passes` times. On a copy smoothed below the cell
  /// (smoothing.hpp) the two differ by the zig-zag the smoothing left, which the chord would add up:
  /// a piece tilted by e out of the tangent is longer by e^2 / 2, and that excess piles up along a
  /// section, while the tangent's part of the tilt averages out. A piece tilted by more than 25 deg
  /// is the shape (a crease) and keeps its length. 0: the chord, as on an unsmoothed mesh, where the
  /// chord is the section (a coarse mesh's facets are the shape).
  SectionArcLength(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                   SectionPlanes planes, double tolerance, int tangent_passes);

  /// Arc length from the start end of every section: the boundary vertices where sections begin
  /// (no face behind them along `direction`), and `axis_starts`: vertices on every section (zero
  /// plane normal) where the sections begin; other such vertices take the value of the nearest
  /// settled neighbour plus the distance to it.
  ArcLengths from_boundary(int direction, const std::vector<int>& axis_starts) const;


 private:
  /// The straight piece of the section through c inside one face, from m (on edge ab) to c.
  struct Link {
    int c, a, b;   ///< m = a + t (b - a); a == b when the edge ca lies in c's plane
    double t;
    double length;  ///< |c - m|, or its part along the section tangent at c (tangent_passes > 0)
    int face;
    int side;  ///< +1 when m lies ahead of c for direction +1, -1 behind
  };
  class Sweep;

  /// The links of vertex c inside `face`.
  void add_links(int c, int face, std::vector<Link>& out) const;
  /// Fills using_ from links_.
  void index_links();
  bool on_every_section(int v) const { return planes_.normal[v].isZero(); }

  const Vertices& vertices_;
  const Faces& faces_;
  const MeshTopology& topology_;
  SectionPlanes planes_;
  double tolerance_;
  bool along_tangent_;  // tangent_passes > 0
  std::vector<Eigen::Vector3d> tangent_;  ///< unit section tangent at each vertex (direction +1)
  std::vector<Link> links_;           ///< grouped by c, each group in face order
  std::vector<int> link_offsets_;     ///< links ending at vertex v: links_[link_offsets_[v] .. link_offsets_[v + 1])
  std::vector<int> using_offsets_;    ///< links whose edge ab has v as an end: using_[using_offsets_[v] ..]
  std::vector<int> using_;
};

}  // namespace freecover::surface_detail
