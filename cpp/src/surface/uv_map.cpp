// Paper Section III-C: per-vertex (u, v) for SoT, SoR and SoTR.
//
// Everything is computed in S_f coordinates (x, y, z), so a rigid motion of mesh and S_f together
// changes nothing. The three types, in the conventions of INTERFACES.md:
//
//   SoT   u = z (eq. 1); v = arc length along the section z = z_c (eqs. 2-3).
//   SoR   u = r phi with r the distance from the z axis and phi counter-clockwise from +x (eq. 4),
//         in [0, 2 pi) on a surface that closes around the axis, else in one interval about 0 cut
//         in the part's widest angular gap (rotation_cut); v = arc length along the half-plane
//         section phi = phi_c (eqs. 5-6).
//   SoTR  u = signed arc length along the horizontal section z = z_c from C_0 (the plane y = 0),
//         positive toward +y (eqs. 7-8: consecutive sections are joined point to point at equal z),
//         in closed form from the point's foot on U (see guide_curve.hpp);
//         v = arc length along the vertical plane P through the point, perpendicular to U at the
//         foot of the point on U (eqs. 9-10).
//
// v = 0 rule: on C_0 it is the end nearer the origin of S_f; on every other section C_i it is the
// end on the same boundary side. That side is "behind" along the section direction
// +/-(normal x plane normal), a direction that the mesh's consistent winding carries from C_0 to
// every section, so neighbouring sections never flip.
//
// Cell shapes on a SoR: u = r phi is the arc length along the circle of radius r at each height, so
// a step du along u is du long on the surface everywhere, and the map preserves area (the Jacobian
// determinant is 1). But a line u = const is not a meridian: it sits at phi = u / r(v), leaning as
// r changes. A step dv along v at fixed u is therefore dv * sqrt(1 + (phi dr/dv)^2) long on the
// surface, and the cells are sheared parallelograms of area du dv whose shear grows with phi and
// with the slope dr/dv of the profile. On a vase this is strongest near the neck and the foot, where
// the profile turns toward the axis (|dr/dv| near 1), and at large phi; at the top and bottom of a
// closed vase r -> 0, each row holds only 2 pi r / du cells and the domain narrows to the axis
// point. On a cylinder (dr/dv = 0) the cells are exact squares. The same shear appears on a SoTR
// after a rounded corner when the profile leans (u then depends on the offset from U).
#include "freecover/surface/uv_map.hpp"
#include "geometry/angle.hpp"
#include "text.hpp"

#include "freecover/error.hpp"
#include "surface/guide_curve.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/section_arc_length.hpp"
#include "surface/sections.hpp"
#include "surface/smoothing.hpp"
#include "surface/uv_faces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <utility>

namespace freecover {

using namespace surface_detail;

namespace {

using detail::degrees;
using detail::format;
using detail::kPi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Above this fraction of the surface area unmapped, folded or collapsed, the grid would be garbage
// over a large part of the surface: refuse. Below it, a fitting type and frame can still show a few
// bad faces (slivers at the boundary, faces at the axis of a SoR), which are left out and reported.
constexpr double kMaxBadAreaFraction = 0.10;
// A C_0 shorter than this fraction of the longest section C_i is not a representative curve C.
constexpr double kShortC0Fraction = 0.5;
// Mean deviation of the face normals from the planes that contain the sweep direction, above which
// the surface does not look like the type about this frame.
constexpr double kMaxMeanDeviationDeg = 10.0;
// The uv maps preserve area on a surface of their type; a larger mismatch means a wrong type or axis.
constexpr double kMaxAreaMismatch = 0.10;
// A vertex this near to a section plane, relative to the mesh's bounding-box diagonal, lies in it.
// Mesh files store float32 (STL) or a few decimals (OBJ, PLY): a vertex placed exactly on a plane
// comes back up to ~1e-7 of its coordinates off it. A tighter band splits, say, the vertices along
// a sector's straight edge into "in the plane" and "just beside it", and the section through an edge
// vertex then seems to start there (v = 0 in the middle of the edge).
constexpr double kOnPlaneRelative = 1e-6;
// The uv map of a noisy mesh measures a copy smoothed at this scale along the surface, m (see
// smoothing.hpp): the job's default cell, well above the vertex-to-vertex zig-zag of a scan (1-3 mm
// edges); the curve U of a SoTR is smoothed again at the same scale. Across the surface the
// smoothing is held to a few noise sigmas, so a real edge of the part keeps its shape.
constexpr double kSmoothingScale = 0.01;
// On a smoothed copy the arc lengths run along section tangents from vertex normals averaged this
// many times over the one-ring (see section_arc_length.hpp): out to about 3 edges, below the cell.
constexpr int kTangentPasses = 8;
// For the arc-length links a vertex this near (in median edge lengths) to the section plane through
// its neighbour lies in it. On a scan an edge of the part that lies in a section plane (the start edge
// on C_0, the end edges) zig-zags across that plane by the noise; with the rounding tolerance above,
// its vertices then seem to have no section behind them and start sections of their own (v = 0 in
// the middle of the edge: 55-61 % spacing CV on a noisy SoTR). Taking the section through the vertex
// instead of through the exact crossing changes the arc length by about (0.1 h)^2 / h = 0.01 h; the
// cap (the scale of a scan's noise, m) keeps a coarse CAD mesh's arc lengths as exact as before.
constexpr double kLinkToleranceEdges = 0.1;
constexpr double kLinkToleranceMax = 0.3e-3;
// For the sections C_0 and U a vertex this many estimated noise sigmas near to their plane lies in it, up
// to this fraction of the median edge. S_f puts those planes along a boundary of the part (the foot of a
// wall in U's, its start edge in C_0's); a scan moves that boundary off the plane both ways wherever the
// surface is not perpendicular to the plane there (a wall leaning at its foot, an irregular mesh's vertex
// normals), and every boundary vertex on the part's side of the plane then broke the section: on a cove
// leaning 0.4 at its foot with 0.1-0.5 mm of noise along the vertex normals (tests/corpus), C_0 came out
// 44-57 mm of its 207 mm on 15 mm edges, U in pieces, and the grid had 139-142 of 226 cells (on 5 mm
// edges the map was refused, 11 % of the area folded; on 2.5 mm, 141-145 cells). Gaussian noise goes
// beyond 4 sigma at one vertex in 16,000; the edge cap keeps the next row of vertices off the plane. On a
// clean mesh (noise ~0) it is the rounding tolerance. The section's points are projected onto the plane
// (see plane_section).
constexpr double kSectionSigmas = 4.0;
constexpr double kSectionEdges = 0.25;
// A SoR whose faces leave no angle wider than this (radians) uncovered closes around the axis: the
// arcs of faces sharing a vertex meet exactly, so this only absorbs rounding.
constexpr double kMinAngularGap = 1e-9;
// level_offsets (a noisy SoR or SoTR): the vertices whose point of the profile (offset, z) lies in the same
// square bin of this side, m, or in the eight around it, make a vertex's level: 5-11 mm of profile about
// it, over which a line fitted is within 0.1 mm of a profile curved at 5 cm radius at its middle.
constexpr double kLevelBin = 0.25 * kSmoothingScale;
// A vertex on the axis of a SoR this near (relative to the diagonal) to the start of C_0 starts it.
constexpr double kAxisStartRelative = 1e-6;

void check_frame(const Eigen::Isometry3d& frame) {
  const Eigen::Matrix3d r = frame.linear();
  if (!frame.matrix().allFinite()) throw InvalidInputError("surface frame S_f has non-finite entries");
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0.0)
    throw InvalidInputError("surface frame S_f: its rotation part is not a rotation matrix");
}

Vertices in_frame(const Vertices& vertices, const Eigen::Isometry3d& frame) {
  const Eigen::Isometry3d to_sf = frame.inverse();
  Vertices out(vertices.rows(), 3);
  for (Eigen::Index v = 0; v < vertices.rows(); ++v)
    out.row(v) = (to_sf * Eigen::Vector3d(vertices.row(v))).transpose();
  return out;
}

/// The vertices the map measures: a noisy mesh smoothed below the cell scale (the same vertices and faces).
MeasuringVertices measured(const MeshIndex& mesh) {
  return smoothed_for_measuring(mesh.vertices(), mesh.faces(), MeshTopology(mesh.vertices(), mesh.faces()),
                                kSmoothingScale);
}

double diagonal(const Vertices& v) { return (v.colwise().maxCoeff() - v.colwise().minCoeff()).norm(); }

const Polyline* longest(const std::vector<Polyline>& pieces) {
  const Polyline* best = nullptr;
  for (const Polyline& p : pieces)
    if (p.length() > 0.0 && (!best || p.length() > best->length())) best = &p;
  return best;
}

const Polyline* nearest_to_origin(const std::vector<Polyline>& pieces) {
  const Polyline* best = nullptr;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const Polyline& p : pieces) {
    const double d = distance_to(p, Eigen::Vector3d::Zero());
    if (p.length() > 0.0 && d < best_distance) {
      best = &p;
      best_distance = d;
    }
  }
  return best;
}

/// Metres: a vertex this near to the plane of C_0 or U lies in it (see kSectionSigmas); `on_plane` the
/// rounding tolerance, `edge` the median edge length, `noise` the estimated sigma.
double section_tolerance_of(double on_plane, double edge, double noise) {
  return std::max(on_plane, std::min(kSectionSigmas * noise, kSectionEdges * edge));
}

struct FrameMesh {
  FrameMesh(Vertices local, const Faces& f, const MeasuringVertices& measuring)
      : vertices(std::move(local)),
        faces(f),
        smoothed(measuring.smoothed),
        topology(vertices, faces),
        edge(median_edge_length(vertices, faces)),
        tolerance(kOnPlaneRelative * diagonal(vertices)),
        link_tolerance(std::max(tolerance, std::min(kLinkToleranceMax, kLinkToleranceEdges * edge))),
        section_tolerance(section_tolerance_of(tolerance, edge, measuring.noise)) {}
  Vertices vertices;  // in S_f coordinates
  const Faces& faces;
  bool smoothed;  // a noisy mesh smoothed for measuring (smoothing.hpp)
  MeshTopology topology;
  double edge;               // metres: the median edge length
  double tolerance;          // metres: a vertex this near to a plane lies in it
  double link_tolerance;     // metres: the same, for the arc-length links (see kLinkToleranceEdges)
  double section_tolerance;  // metres: the same, for the sections C_0 and U (see kSectionSigmas)
};

/// Curve C_0 in S_f coordinates, v = 0 first, vertices within `tol` (m) of its plane in it; nullopt when
/// the section misses the mesh.
std::optional<Polyline> c0_in_frame(const Vertices& v, const Faces& f, double tol, SurfaceType type) {
  std::vector<Polyline> pieces;
  const Polyline* chosen = nullptr;
  switch (type) {
    case SurfaceType::SoT:
      pieces = plane_section(v, f, Eigen::Vector3d::UnitZ(), 0.0, tol);
      chosen = longest(pieces);
      break;
    case SurfaceType::SoR:
      pieces = clip_to_half_space(plane_section(v, f, Eigen::Vector3d::UnitY(), 0.0, tol), Eigen::Vector3d::UnitX());
      chosen = longest(pieces);
      break;
    case SurfaceType::SoTR:
      pieces = plane_section(v, f, Eigen::Vector3d::UnitY(), 0.0, tol);
      chosen = nearest_to_origin(pieces);  // p_0, the origin, lies on C_0
      break;
  }
  if (!chosen) return std::nullopt;
  Polyline c0 = *chosen;
  start_near(c0, Eigen::Vector3d::Zero());
  return c0;
}

/// The point of the polyline reached from point `from` by walking `step` (+1 or -1) points at a time
/// until `length` (m) is walked or the polyline ends.
Eigen::Vector3d walked(const Polyline& line, int from, int step, double length) {
  const int n = static_cast<int>(line.points.size());
  double run = 0.0;
  for (int i = from; run < length && i + step >= 0 && i + step < n; i += step) {
    run += (line.points[i + step] - line.points[i]).norm();
    from = i + step;
  }
  return line.points[from];
}

/// Curve U of a SoTR in S_f coordinates, ordered so that it runs toward +y where it passes nearest
/// to the origin (p_0), over a chord of the cell scale either side (one segment there can be a back-step
/// of the noise: a foot vertex taken onto the plane just behind its neighbour reversed U's u on a
/// noisy coarse wall); smoothed at the cell scale on a smoothed copy (its section planes turn with its
/// direction, and its length is u).
std::optional<Polyline> guide_in_frame(const FrameMesh& m) {
  const std::vector<Polyline> pieces =
      plane_section(m.vertices, m.faces, Eigen::Vector3d::UnitZ(), 0.0, m.section_tolerance);
  const Polyline* chosen = nearest_to_origin(pieces);
  if (!chosen) return std::nullopt;
  Polyline u = m.smoothed ? smoothed_curve(*chosen, kSmoothingScale) : *chosen;
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < u.points.size(); ++i) {
    const double d = distance_to(Polyline{{u.points[i], u.points[i + 1]}, {0}, false}, Eigen::Vector3d::Zero());
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  const int at = static_cast<int>(nearest);
  if ((walked(u, at + 1, 1, kSmoothingScale) - walked(u, at, -1, kSmoothingScale)).y() < 0.0) {
    std::reverse(u.points.begin(), u.points.end());
    std::reverse(u.faces.begin(), u.faces.end());
  }
  return u;
}

std::string extent_hint(const Vertices& v) {
  const Eigen::RowVector3d lo = v.colwise().minCoeff();
  const Eigen::RowVector3d hi = v.colwise().maxCoeff();
  char text[256];
  std::snprintf(text, sizeof text, "the part spans x [%.3f, %.3f], y [%.3f, %.3f], z [%.3f, %.3f] m in S_f coordinates",
                lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z());
  return text;
}

const char* c0_plane_name(SurfaceType type) {
  switch (type) {
    case SurfaceType::SoT: return "the xy-plane of S_f";
    case SurfaceType::SoR: return "the half-plane phi = 0 of S_f (y = 0, x > 0)";
    case SurfaceType::SoTR: return "the xz-plane of S_f";
  }
  return "";
}

/// +1 or -1: the section direction (normal x plane normal) that runs along C_0 from its front end,
/// summed over the whole curve (length-weighted): one face next to the front end can lean or zig-zag
/// back on a scan and would flip the orientation of every section.
int direction_from_front(const Polyline& c0, const MeshTopology& topology, const Eigen::Vector3d& plane_normal) {
  double along = 0.0;
  for (std::size_t i = 0; i + 1 < c0.points.size(); ++i)
    along += topology.face_normal(c0.faces[i]).cross(plane_normal).dot(c0.points[i + 1] - c0.points[i]);
  return along >= 0.0 ? 1 : -1;
}

/// SoR: the half-plane through the axis and each vertex; its normal is the sweep direction phi-hat.
SectionPlanes rotation_planes(const FrameMesh& m) {
  SectionPlanes planes;
  planes.half_planes = true;
  planes.normal.resize(m.vertices.rows());
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
    const Eigen::Vector3d p = m.vertices.row(v);
    const double r = p.head<2>().norm();
    planes.normal[v] = r > m.tolerance ? Eigen::Vector3d(-p.y() / r, p.x() / r, 0.0) : Eigen::Vector3d::Zero();
  }
  return planes;
}

SectionPlanes uniform_planes(const FrameMesh& m, const Eigen::Vector3d& normal) {
  SectionPlanes planes;
  planes.normal.assign(m.vertices.rows(), normal);
  return planes;
}

/// Sums over the vertices of a level (see level_offsets) in the plane of their profile: count, and
/// of d (the offset from the axis or from U), z, d^2, z^2, d z.
struct LevelSums {
  double n = 0.0, d = 0.0, z = 0.0, dd = 0.0, zz = 0.0, dz = 0.0;
  void add(double di, double zi) {
    n += 1.0;
    d += di;
    z += zi;
    dd += di * di;
    zz += zi * zi;
    dz += di * zi;
  }
  void add(const LevelSums& o, double sign) {
    n += sign * o.n;
    d += sign * o.d;
    z += sign * o.z;
    dd += sign * o.dd;
    zz += sign * o.zz;
    dz += sign * o.dz;
  }
  /// d of the point (di, zi) moved onto the line the sums fit best (total least squares: the local
  /// profile, whatever its slope, a flange's as well as a wall's).
  double offset_on_line(double di, double zi) const {
    const double mean_d = d / n, mean_z = z / n;
    const double cdd = dd / n - mean_d * mean_d, czz = zz / n - mean_z * mean_z, cdz = dz / n - mean_d * mean_z;
    const double along = 0.5 * std::atan2(2.0 * cdz, cdd - czz);  // the profile's direction in (d, z)
    const double t = (di - mean_d) * std::cos(along) + (zi - mean_z) * std::sin(along);
    return mean_d + t * std::cos(along);
  }
};

/// The offset of each vertex's level from the axis (SoR: r) or from U (SoTR: rho), on a smoothed
/// copy, m. u multiplies that offset by the angle swept since C_0 (u = r phi; u = s - rho Theta), and
/// on a SoR or a SoTR it is the same all along a level (the same curve C in every section). A scan
/// vertex's own offset keeps the noise the smoothing leaves (0.17 mm rms at 0.5 mm, at the wavelengths
/// of 2-3 cm that Taubin passes), which the angle multiplies: up to 1.5 mm of u at phi = pi. That noise
/// moves the vertex along its normal, which lies in the plane of its profile, across the profile; so
/// the vertex is moved onto the profile line fitted to its level between C_0 and itself.
///
/// Its level is the vertices near its point of the profile: those whose (offset, z) lies in the same
/// square bin of kLevelBin or in one of the eight around it (5-11 mm of profile; the noise moves a
/// vertex across the profile by a tenth of that), and whose `along` (u before this, m) lies between 0
/// and its own, widened by a cell either side. Not the vertices of the same v: where the sections do
/// not start on one level (a part cut obliquely), one v is a different point of the profile in every
/// section. That keeps the vertex's place along the profile and takes its noise out to the precision
/// of hundreds of samples. A vertex without v or offset (NaN: on the axis), or with fewer than 3 on its
/// level, keeps its own offset.
std::vector<double> level_offsets(const FrameMesh& m, const std::vector<double>& along,
                                  const std::vector<double>& offset, const ArcLengths& v_arc) {
  const int n = static_cast<int>(m.vertices.rows());
  const auto usable = [&](int i) { return std::isfinite(v_arc.value[i]) && std::isfinite(offset[i]); };
  double d_min = std::numeric_limits<double>::infinity(), z_min = d_min;
  for (int i = 0; i < n; ++i)
    if (usable(i)) {
      d_min = std::min(d_min, offset[i]);
      z_min = std::min(z_min, m.vertices(i, 2));
    }
  // Bins keyed by (offset bin) * kRow + (z bin), each vertex's entry sorted by bin, then along.
  constexpr std::int64_t kRow = std::int64_t{1} << 31;
  struct Entry {
    std::int64_t bin;
    double along;
    int vertex;
    bool operator<(const Entry& o) const { return bin != o.bin ? bin < o.bin : along < o.along; }
  };
  std::vector<Entry> entries;
  for (int i = 0; i < n; ++i)
    if (usable(i))
      entries.push_back({static_cast<std::int64_t>(std::floor((offset[i] - d_min) / kLevelBin)) * kRow +
                             static_cast<std::int64_t>(std::floor((m.vertices(i, 2) - z_min) / kLevelBin)),
                         along[i], i});
  std::sort(entries.begin(), entries.end());
  std::vector<LevelSums> prefix(entries.size() + 1);  // over all entries: a bin's range is a difference
  std::vector<std::int64_t> bins;                     // the occupied bins, ascending
  std::vector<std::size_t> first;                     // where each starts in `entries` (one more at the end)
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const int v = entries[k].vertex;
    prefix[k + 1] = prefix[k];
    prefix[k + 1].add(offset[v] - d_min, m.vertices(v, 2) - z_min);
    if (bins.empty() || bins.back() != entries[k].bin) {
      bins.push_back(entries[k].bin);
      first.push_back(k);
    }
  }
  first.push_back(entries.size());
  std::vector<double> out = offset;
  struct Window {
    std::size_t lo, hi, end;  // entries [lo, hi) of a neighbouring bin lie in the vertex's window, up to end
  };
  std::vector<Window> around;
  for (std::size_t b = 0; b < bins.size(); ++b) {
    around.clear();
    for (std::int64_t step : {-kRow - 1, -kRow, -kRow + 1, std::int64_t{-1}, std::int64_t{0}, std::int64_t{1},
                              kRow - 1, kRow, kRow + 1}) {
      const auto it = std::lower_bound(bins.begin(), bins.end(), bins[b] + step);
      if (it != bins.end() && *it == bins[b] + step) {
        const std::size_t c = static_cast<std::size_t>(it - bins.begin());
        around.push_back({first[c], first[c], first[c + 1]});
      }
    }
    for (std::size_t k = first[b]; k < first[b + 1]; ++k) {  // along ascending: the windows only move up
      const double at = entries[k].along;
      const double from = std::min(0.0, at - kSmoothingScale), to = std::max(0.0, at + kSmoothingScale);
      LevelSums level;
      for (Window& w : around) {
        while (w.lo < w.end && entries[w.lo].along < from) ++w.lo;
        w.hi = std::max(w.hi, w.lo);
        while (w.hi < w.end && entries[w.hi].along <= to) ++w.hi;
        level.add(prefix[w.hi], 1.0);
        level.add(prefix[w.lo], -1.0);
      }
      const int i = entries[k].vertex;
      if (level.n >= 3.0) out[i] = d_min + level.offset_on_line(offset[i] - d_min, m.vertices(i, 2) - z_min);
    }
  }
  return out;
}

/// SoTR: the plane P through each vertex.
SectionPlanes guide_planes(const std::vector<GuideFoot>& feet) {
  SectionPlanes planes;
  for (const GuideFoot& f : feet) planes.normal.push_back(f.plane_normal);
  return planes;
}

/// SoTR: u, the arc length along each vertex's level curve from C_0, from the closed form of
/// GuideCurve with rho from the vertex's level on a smoothed copy (level_offsets).
///
/// u is measured from C_0 itself, the section by the plane y = 0, as INTERFACES.md defines it. The
/// closed form measures it from the plane P through p_0 instead, perpendicular to U's direction at
/// that one point; a level curve at offset rho from U then starts rho times the angle between the two
/// planes away from C_0. On a clean mesh that angle is the tilt of S_f off U; on a scan it is the
/// direction noise of U at p_0 (about 0.03 rad at 0.5 mm of noise after U's smoothing: 1.4 mm of u on
/// a wall leaning 48 mm off U, the same shift along the whole level curve). So every vertex's u loses
/// the u of the point of C_0 at its own v: the same point of the curve C, on the same level curve.
/// Vertices without v keep the closed form.
void sotr_u(const FrameMesh& m, const GuideCurve& guide, const std::vector<GuideFoot>& feet, const Polyline& c0,
            const ArcLengths& v_arc, UvMap& map) {
  const int num_vertices = static_cast<int>(feet.size());
  std::vector<double> along(num_vertices), rho(num_vertices);
  for (int v = 0; v < num_vertices; ++v) {
    along[v] = feet[v].u();
    rho[v] = feet[v].rho;
  }
  if (m.smoothed) rho = level_offsets(m, along, rho, v_arc);

  const int n = static_cast<int>(c0.points.size());
  Vertices points(n, 3);
  std::vector<double> arc(n, 0.0);
  for (int i = 0; i < n; ++i) {
    points.row(i) = c0.points[i].transpose();
    if (i > 0) arc[i] = arc[i - 1] + (c0.points[i] - c0.points[i - 1]).norm();
  }
  const std::vector<GuideFoot> on_c0 = guide.feet(points);
  const auto u_on_c0 = [&](double v) {  // linear in C_0's arc length, held at its ends
    const int i = std::clamp(static_cast<int>(std::upper_bound(arc.begin(), arc.end(), v) - arc.begin()), 1, n - 1);
    const double step = arc[i] - arc[i - 1];
    const double t = step > 0.0 ? std::clamp((v - arc[i - 1]) / step, 0.0, 1.0) : 1.0;
    return on_c0[i - 1].u() + t * (on_c0[i].u() - on_c0[i - 1].u());
  };
  for (int v = 0; v < num_vertices; ++v)
    map.vertex_uv(v, 0) = feet[v].along - rho[v] * feet[v].turn -
                          (std::isfinite(v_arc.value[v]) ? u_on_c0(v_arc.value[v]) : 0.0);
}

/// Arc length from the v = 0 end of every section, oriented by C_0.
ArcLengths v_from_start(const FrameMesh& m, const SectionPlanes& planes, const Polyline& c0,
                        const Eigen::Vector3d& c0_plane_normal) {
  const int direction = direction_from_front(c0, m.topology, c0_plane_normal);
  SectionArcLength arc(m.vertices, m.faces, m.topology, planes, m.link_tolerance, m.smoothed ? kTangentPasses : 0);
  std::vector<int> axis_starts;  // a SoR whose C_0 starts on the axis (a closed bottom, an apex)
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v)
    if (planes.normal[v].isZero() && (Eigen::Vector3d(m.vertices.row(v)) - c0.points.front()).norm() <= kAxisStartRelative * diagonal(m.vertices))
      axis_starts.push_back(static_cast<int>(v));
  return arc.from_boundary(direction, axis_starts);
}

/// The angle of each vertex about the axis, in [0, 2 pi); 0 for a vertex on the axis (see has_angle).
std::vector<double> vertex_angles(const FrameMesh& m) {
  std::vector<double> phi(m.vertices.rows(), 0.0);
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
    const double a = std::atan2(m.vertices(v, 1), m.vertices(v, 0));
    phi[v] = a < 0.0 ? a + 2.0 * kPi : a;
  }
  return phi;
}

bool has_angle(const FrameMesh& m, int v) { return m.vertices.row(v).head<2>().norm() > m.tolerance; }

/// Where u is cut around the axis, radians: 0 (the half-plane of C_0) when the faces cover every
/// angle (the surface closes around the axis), else the middle of the widest angle no face covers.
/// A partial surface of revolution (a half bell, a scanned half shell) then gets one contiguous
/// phi range, phi in (cut - 2 pi, cut), with its faces near phi = 0 on either side of C_0 (a scan's
/// noise puts some at phi slightly below 0) kept beside each other rather than 2 pi apart. Each face
/// covers the short arc through its corners' angles (corners on the axis have none).
double rotation_cut(const FrameMesh& m, const std::vector<double>& phi) {
  std::vector<std::pair<double, double>> covered;  // [from, to] in [0, 2 pi]
  for (int f = 0; f < static_cast<int>(m.faces.rows()); ++f) {
    std::array<double, 3> a{};
    int n = 0;
    for (int c = 0; c < 3; ++c)
      if (has_angle(m, m.faces(f, c))) a[n++] = phi[m.faces(f, c)];
    if (n == 0) continue;
    std::sort(a.begin(), a.begin() + n);
    // The arc is the circle minus the widest step between consecutive corners (cyclically).
    int widest = n - 1;
    double widest_step = a[0] + 2.0 * kPi - a[n - 1];
    for (int i = 0; i + 1 < n; ++i)
      if (a[i + 1] - a[i] > widest_step) {
        widest_step = a[i + 1] - a[i];
        widest = i;
      }
    if (widest == n - 1) {  // the arc runs up from a[0] without passing 2 pi
      covered.emplace_back(a[0], a[n - 1]);
    } else {  // it runs from a[widest + 1] up through 2 pi round to a[widest]
      covered.emplace_back(a[widest + 1], 2.0 * kPi);
      covered.emplace_back(0.0, a[widest]);
    }
  }
  if (covered.empty()) return 0.0;
  std::sort(covered.begin(), covered.end());
  double best_gap = kMinAngularGap, cut = 0.0;
  double reach = covered.front().second;
  const auto gap = [&](double from, double to) {
    if (to - from > best_gap) {
      best_gap = to - from;
      cut = 0.5 * (from + to);
    }
  };
  for (const auto& [from, to] : covered) {
    gap(reach, from);
    reach = std::max(reach, to);
  }
  gap(reach, covered.front().first + 2.0 * kPi);  // round past 2 pi to the first covered angle
  return cut >= 2.0 * kPi ? cut - 2.0 * kPi : cut;
}

/// u = r phi with phi in (cut - 2 pi, cut] (see rotation_cut), on a closed surface in [0, 2 pi); a
/// vertex within the tolerance of the half-plane phi = 0 gets phi = 0. On a smoothed copy r is the
/// radius of the vertex's level (level_offsets).
void rotation_u(const FrameMesh& m, const ArcLengths& v_arc, UvMap& map) {
  const std::vector<double> phi = vertex_angles(m);
  const double cut = rotation_cut(m, phi);
  const Eigen::Index n = m.vertices.rows();
  std::vector<double> angle(n), radius(n), along(n);
  for (Eigen::Index v = 0; v < n; ++v) {
    angle[v] = cut > 0.0 && phi[v] > cut ? phi[v] - 2.0 * kPi : phi[v];
    if (m.vertices(v, 0) > 0.0 && std::abs(m.vertices(v, 1)) <= m.tolerance) angle[v] = 0.0;
    radius[v] = has_angle(m, static_cast<int>(v)) ? m.vertices.row(v).head<2>().norm() : kNaN;
    along[v] = radius[v] * angle[v];
  }
  if (m.smoothed) radius = level_offsets(m, along, radius, v_arc);
  map.vertex_u_period.resize(n);
  for (Eigen::Index v = 0; v < n; ++v) {
    const bool on_axis = !has_angle(m, static_cast<int>(v));
    map.vertex_uv(v, 0) = on_axis ? 0.0 : radius[v] * angle[v];
    map.vertex_u_period[v] = on_axis ? 0.0 : 2.0 * kPi * radius[v];
  }
}

void add_warning_if(bool condition, UvMap& map, const std::string& text) {
  if (condition) map.warnings.push_back(text);
}

/// Area-weighted mean angle, degrees, between the face normals and the planes containing the sweep
/// direction: 0 on a surface of the type.
double mean_normal_deviation_deg(const FrameMesh& m, const SectionPlanes& sweep) {
  double weighted = 0.0, total = 0.0;
  for (int f = 0; f < static_cast<int>(m.faces.rows()); ++f) {
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) direction += sweep.normal[m.faces(f, c)];
    if (direction.norm() == 0.0) continue;
    const double s = std::min(1.0, std::abs(m.topology.face_normal(f).dot(direction.normalized())));
    weighted += m.topology.face_area(f) * std::asin(s);
    total += m.topology.face_area(f);
  }
  return total > 0.0 ? degrees(weighted / total) : 0.0;
}

void diagnose(const FrameMesh& m, const SectionPlanes& sweep, const ArcLengths& v_arc, UvMap& map) {
  const char* type = to_string(map.type);
  const int num_vertices = static_cast<int>(m.vertices.rows());
  const UvFaces uv = classify_uv_faces(m.vertices, m.faces, map.vertex_uv, map.vertex_u_period);
  double area = 0.0;
  for (int f = 0; f < static_cast<int>(m.faces.rows()); ++f) area += m.topology.face_area(f);

  int unreached = 0;
  for (int v = 0; v < num_vertices; ++v) unreached += !map.vertex_uv.row(v).allFinite();
  if (unreached == num_vertices)
    throw InvalidInputError(std::string(type) + ": no section C_i has a start end reachable from curve C_0 (closed "
                            "sections, as on a tube, are not supported): check the surface type and S_f");
  const double bad_fraction = uv.unusable_area / area;
  const std::string bad_summary =
      format("%.0f unmapped, %.0f folded, %.0f collapsed", uv.unmapped, uv.folded, uv.collapsed) +
      format(" faces (%.1f%% of the area", 100.0 * bad_fraction) +
      (uv.first_bad >= 0 ? ", e.g. face " + std::to_string(uv.first_bad) + ")" : ")");
  if (bad_fraction > kMaxBadAreaFraction)
    throw InvalidInputError(std::string(type) + " uv map does not fit this mesh and S_f: " + bad_summary +
                            "; uv folds mean the sections cross each other: check the surface type and that the S_f z "
                            "axis lies along the axis A");
  add_warning_if(uv.unmapped + uv.folded + uv.collapsed > 0, map, bad_summary + " are left out of the uv domain");
  add_warning_if(unreached > 0, map,
                 format("%.0f vertices lie on sections that do not reach the start side of C_0 (uv = NaN)", unreached));
  const int extrapolated = v_arc.extrapolated;
  add_warning_if(extrapolated > num_vertices / 100, map,
                 format("%.0f vertices got their arc length by extrapolation from a neighbour (no face fed them)",
                        extrapolated));

  const double c0_length = map.c0.length();
  double longest_section = 0.0;
  for (int v = 0; v < num_vertices; ++v)
    if (std::isfinite(map.vertex_uv(v, 1))) longest_section = std::max(longest_section, map.vertex_uv(v, 1));
  add_warning_if(c0_length < kShortC0Fraction * longest_section, map,
                 format("curve C_0 is %.1f mm long while the sections C_i reach %.1f mm: C_0 is not a representative "
                        "curve C; check that the S_f z axis lies along the axis A",
                        1e3 * c0_length, 1e3 * longest_section));
  const double deviation = mean_normal_deviation_deg(m, sweep);
  add_warning_if(deviation > kMaxMeanDeviationDeg, map,
                 std::string("the surface does not look like a ") + type +
                     format(" about this S_f: face normals lean %.1f deg on average (area-weighted) out of the "
                            "planes that contain the sweep direction (0 for a perfect fit)",
                            deviation));
  const double ratio = uv.uv_area / (area - uv.unusable_area);
  add_warning_if(std::abs(ratio - 1.0) > kMaxAreaMismatch, map,
                 format("the uv domain has %.0f%% of the surface's area (the map should preserve area): the surface is "
                        "stretched in uv; check the surface type and S_f",
                        100.0 * ratio));
}

}  // namespace

SurfaceType surface_type_from_string(const std::string& name) {
  if (name == "SoT") return SurfaceType::SoT;
  if (name == "SoR") return SurfaceType::SoR;
  if (name == "SoTR") return SurfaceType::SoTR;
  throw InvalidInputError("unknown surface type '" + name + "' (expected SoT, SoR or SoTR)");
}

const char* to_string(SurfaceType type) {
  switch (type) {
    case SurfaceType::SoT: return "SoT";
    case SurfaceType::SoR: return "SoR";
    case SurfaceType::SoTR: return "SoTR";
  }
  return "?";
}

double Curve::length() const {
  double total = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) total += (points[i] - points[i - 1]).norm();
  return total;
}

Curve curve_c0(const MeshIndex& mesh, SurfaceType type, const Eigen::Isometry3d& frame) {
  check_frame(frame);
  const MeasuringVertices measuring = measured(mesh);
  const Vertices v = in_frame(measuring.vertices, frame);
  const double tol = section_tolerance_of(kOnPlaneRelative * diagonal(v), median_edge_length(v, mesh.faces()), measuring.noise);
  const std::optional<Polyline> c0 = c0_in_frame(v, mesh.faces(), tol, type);  // (no topology: the GUI asks often)
  Curve curve;
  if (c0)
    for (const Eigen::Vector3d& p : c0->points) curve.points.push_back(frame * p);
  return curve;
}

UvMap build_uv_map(const MeshIndex& mesh, SurfaceType type, const Eigen::Isometry3d& frame) {
  check_frame(frame);
  const MeasuringVertices measuring = measured(mesh);
  const FrameMesh m(in_frame(measuring.vertices, frame), mesh.faces(), measuring);

  const std::optional<Polyline> c0 = c0_in_frame(m.vertices, m.faces, m.section_tolerance, type);
  if (!c0)
    throw InvalidInputError(std::string(to_string(type)) + ": curve C_0, the section of the mesh by " +
                            c0_plane_name(type) + ", misses the mesh; " + extent_hint(m.vertices) +
                            ": move or turn S_f so that this plane cuts the part");

  UvMap map;
  map.type = type;
  map.frame = frame;
  map.vertex_uv.resize(m.vertices.rows(), 2);
  for (const Eigen::Vector3d& p : c0->points) map.c0.points.push_back(frame * p);

  SectionPlanes sweep;  // the planes of the v sections; their normals are the sweep direction
  ArcLengths v_arc;
  switch (type) {
    case SurfaceType::SoT: {
      sweep = uniform_planes(m, Eigen::Vector3d::UnitZ());
      v_arc = v_from_start(m, sweep, *c0, Eigen::Vector3d::UnitZ());
      map.vertex_uv.col(0) = m.vertices.col(2);
      break;
    }
    case SurfaceType::SoR: {
      sweep = rotation_planes(m);
      v_arc = v_from_start(m, sweep, *c0, Eigen::Vector3d::UnitY());
      rotation_u(m, v_arc, map);
      break;
    }
    case SurfaceType::SoTR: {
      const std::optional<Polyline> u = guide_in_frame(m);
      if (!u)
        throw InvalidInputError("SoTR: curve U, the section of the mesh by the xy-plane of S_f, misses the mesh; " +
                                extent_hint(m.vertices) + ": move S_f so that its xy-plane cuts the part");
      const GuideCurve guide(*u);
      const std::vector<GuideFoot> feet = guide.feet(m.vertices);
      sweep = guide_planes(feet);
      v_arc = v_from_start(m, sweep, *c0, Eigen::Vector3d::UnitY());
      sotr_u(m, guide, feet, *c0, v_arc, map);
      break;
    }
  }
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) map.vertex_uv(v, 1) = v_arc.value[v];
  diagnose(m, sweep, v_arc, map);
  return map;
}

}  // namespace freecover
