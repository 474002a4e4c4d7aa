#include "surface/smoothing.hpp"
#include "geometry/angle.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace freecover::surface_detail {

namespace {

using detail::kPi;
using detail::radians;
// Taubin's pass-band pair (k_PB = 1 / lambda + 1 / mu ~ 0.1): what varies over more than about ten
// edges passes, the vertex-to-vertex zig-zag is damped.
constexpr double kLambda = 0.6307;
constexpr double kMu = -0.6732;
// Each lambda|mu pair diffuses about one edge; a cap keeps the cost linear on very fine meshes.
constexpr int kMaxPairs = 12;
// The normals the steps move along, and the crease sides, are those of the positions of every second
// pair: the first pair takes out most of the vertex-to-vertex jitter that tilts them, the later ones
// turn them by a fraction of a degree (each refresh, a pass over the faces and one over the one-rings,
// was a fifth of the smoothing's time).
constexpr int kPairsPerNormals = 2;
// estimate_noise: the robust spread of (umbrella height - its one-ring mean) is this many times the
// sigma of Gaussian noise along the normals (1.36-1.41, measured on planes and cylinders of radius
// 3 cm to 15 cm, regular and jittered triangulations, sigma 0.01-0.3 mm on 2.5 mm edges).
constexpr double kNoiseSpread = 1.37;
// estimate_noise looks at about this many interior vertices, evenly spread over the vertex list: the
// median of 20,000 is known to about 1 %, and a 1M-face mesh pays for 1 in 25 of its vertices.
constexpr int kNoiseSamples = 20000;
// A mesh whose estimated noise is below this fraction of its median edge is measured as it is: its
// zig-zag slope (about 1.4 noise / edge) adds under 0.01 % to an arc length (under 0.1 mm on a metre).
// A clean irregular triangulation of a cylinder of radius 3 cm reads 0.01 of its edge (the valence
// pattern bends the umbrella heights), of 15 cm 0.002: a tight fillet everywhere may be smoothed, to
// no harm (see kClampSigmas), a smooth part is not.
constexpr double kNoiseFloorEdges = 0.005;
// No vertex of the smoothed copy is more than this many noise sigmas from where it was (see the
// header): Gaussian noise goes beyond 4 sigma at one vertex in 16,000.
constexpr double kClampSigmas = 4.0;
// smoothed_curve: a point where the chords `scale` long before and after it turn by more than this
// is a corner of the curve. Noise turns them by about 1.4 noise / scale (4 deg at 0.5 mm and 1 cm),
// a curve of radius R by scale / R (4 deg at R = 15 cm).
constexpr double kCurveCornerDeg = 30.0;

// The umbrella steps average a vertex with the neighbours whose normals lie within 30 deg of its own:
// the two sides of a crease (a machined edge turns the normal by 60 deg or more) are not mixed, and a
// vertex on the crease (its normal between the sides', 30 deg or more from each) stays, so the edge
// is not rounded. The noise tilts the normals of the mesh being smoothed by a few degrees (up to
// about 10 deg on the scan's own at 0.5 mm on 2.5 mm edges), a neighbour across a crease by tens.
const double kCreaseSideCos = std::cos(radians(30.0));

/// Vertex one-rings in compressed rows: the neighbours of v with the number of faces that share the
/// edge (2 inside, 1 on the boundary), so that the umbrella mean weighs them as the faces do.
struct Rings {
  std::vector<int> offset, neighbour, weight;

  Rings(const Faces& f, const MeshTopology& topology, Eigen::Index num_vertices) {
    offset.assign(num_vertices + 1, 0);
    std::vector<int> around;
    for (int v = 0; v < static_cast<int>(num_vertices); ++v) {
      around.clear();
      for (const int* face = topology.faces_begin(v); face != topology.faces_end(v); ++face)
        for (int c = 0; c < 3; ++c)
          if (f(*face, c) == v) {
            around.push_back(f(*face, (c + 1) % 3));
            around.push_back(f(*face, (c + 2) % 3));
          }
      std::sort(around.begin(), around.end());
      for (std::size_t i = 0; i < around.size();) {
        std::size_t j = i + 1;
        while (j < around.size() && around[j] == around[i]) ++j;
        neighbour.push_back(around[i]);
        weight.push_back(static_cast<int>(j - i));
        i = j;
      }
      offset[v + 1] = static_cast<int>(neighbour.size());
    }
  }

  /// The umbrella vector, the mean of the one-ring of v minus p[v], with the weights `side_weight`
  /// (entry by entry of `weight`) and 1 / their sum.
  Eigen::Vector3d umbrella(const Vertices& p, const std::vector<int>& side_weight, double inverse_total, int v) const {
    if (inverse_total == 0.0) return Eigen::Vector3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = offset[v]; i < offset[v + 1]; ++i) sum += side_weight[i] * p.row(neighbour[i]).transpose();
    return sum * inverse_total - p.row(v).transpose();
  }
};

/// Area-weighted unit vertex normals of the current positions.
void vertex_normals(const Vertices& p, const Faces& f, std::vector<Eigen::Vector3d>& normal) {
  std::fill(normal.begin(), normal.end(), Eigen::Vector3d::Zero());
  for (int i = 0; i < static_cast<int>(f.rows()); ++i) {
    const Eigen::Vector3d n = doubled_area_vector(p, f, i);
    for (int c = 0; c < 3; ++c) normal[f(i, c)] += n;
  }
  for (Eigen::Vector3d& n : normal)
    if (n.norm() > 0.0) n.normalize();
}

/// The ring weights of the neighbours on each interior vertex's side of a crease (normals within
/// kCreaseSideCos of its own, 0 for the others), and 1 / their sum (0: on the crease, the vertex stays).
struct SideWeights {
  std::vector<int> weight;
  std::vector<double> inverse_total;  // per entry of `interior`
};

void side_weights(const Rings& rings, const std::vector<Eigen::Vector3d>& normal, const std::vector<int>& interior,
                  SideWeights& out) {
  out.weight.assign(rings.weight.size(), 0);
  out.inverse_total.assign(interior.size(), 0.0);
  for (std::size_t k = 0; k < interior.size(); ++k) {
    const int v = interior[k];
    int total = 0;
    for (int i = rings.offset[v]; i < rings.offset[v + 1]; ++i)
      if (normal[rings.neighbour[i]].dot(normal[v]) >= kCreaseSideCos) {
        out.weight[i] = rings.weight[i];
        total += rings.weight[i];
      }
    if (total > 0) out.inverse_total[k] = 1.0 / total;
  }
}

/// One umbrella step of `factor` on the interior vertices, along the normals, within each crease side:
/// p += factor ((mean of the one-ring's side - p) . n) n.
void umbrella_step(Vertices& p, const Rings& rings, const SideWeights& side, const std::vector<Eigen::Vector3d>& normal,
                   const std::vector<int>& interior, double factor, std::vector<double>& step) {
  for (std::size_t i = 0; i < interior.size(); ++i) {
    const int v = interior[i];
    step[i] = factor * rings.umbrella(p, side.weight, side.inverse_total[i], v).dot(normal[v]);
  }
  for (std::size_t i = 0; i < interior.size(); ++i) p.row(interior[i]) += step[i] * normal[interior[i]].transpose();
}

/// The boundary curves as chains of vertices (a closed loop repeats its first vertex at the end). A
/// vertex where boundary loops meet (not two boundary neighbours) ends a chain and is not moved; the
/// corners of the outline are found and kept by smoothed_curve, at the cell scale (a corner test
/// vertex by vertex would also stop at the noise: 0.5 mm on 2.5 mm edges turns one in 40 by 45 deg).
struct BoundaryChains {
  std::vector<std::vector<int>> chains;
  std::vector<char> closed;
};

BoundaryChains boundary_chains(const Vertices& vertices, const Rings& rings, const MeshTopology& topology) {
  const int n = static_cast<int>(vertices.rows());
  std::vector<std::array<int, 2>> next(n, {-1, -1});
  std::vector<char> stop(n, 0);
  for (int v = 0; v < n; ++v) {
    if (!topology.on_boundary(v)) continue;
    int found = 0;
    for (int i = rings.offset[v]; i < rings.offset[v + 1]; ++i)
      if (rings.weight[i] == 1) {
        if (found < 2) next[v][found] = rings.neighbour[i];
        ++found;
      }
    if (found != 2) {
      next[v] = {-1, -1};
      stop[v] = 1;
    }
  }
  BoundaryChains out;
  std::vector<char> visited(n, 0);
  const auto walk = [&](int from, int first) {  // from `from` through `first` to the next stop
    std::vector<int> chain{from, first};
    for (int previous = from, v = first; !stop[v] && !visited[v];) {
      visited[v] = 1;
      const int w = next[v][0] == previous ? next[v][1] : next[v][0];
      chain.push_back(w);
      previous = v;
      v = w;
    }
    return chain;
  };
  for (int v = 0; v < n; ++v)
    if (stop[v] && topology.on_boundary(v))
      for (int k = 0; k < 2; ++k)
        if (next[v][k] >= 0 && !stop[next[v][k]] && !visited[next[v][k]]) {
          out.chains.push_back(walk(v, next[v][k]));
          out.closed.push_back(0);
        }
  for (int v = 0; v < n; ++v)
    if (topology.on_boundary(v) && !stop[v] && !visited[v]) {  // a loop without a stop
      visited[v] = 1;
      out.chains.push_back(walk(v, next[v][0]));
      out.closed.push_back(1);
    }
  return out;
}

/// The boundary curves smoothed as curves at `scale` (smoothed_curve), each vertex moved across its
/// curve only: a planar edge stays in its plane (the fit lies in it) and no vertex slides along the
/// edge (which would shift its uv). Chain ends that are stops stay.
void smooth_boundary(Vertices& p, const BoundaryChains& boundary, double scale) {
  for (std::size_t c = 0; c < boundary.chains.size(); ++c) {
    const std::vector<int>& chain = boundary.chains[c];
    Polyline curve;
    curve.closed = boundary.closed[c] != 0;
    for (int v : chain) curve.points.push_back(p.row(v).transpose());
    const Polyline smooth = smoothed_curve(curve, scale);
    const std::size_t first = curve.closed ? 0 : 1, last = chain.size() - 1;
    for (std::size_t i = first; i < last; ++i) {
      const std::size_t before = i > 0 ? i - 1 : last - 1;  // a closed chain repeats its first vertex last
      const Eigen::Vector3d t = (curve.points[i + 1] - curve.points[before]).normalized();
      Eigen::Vector3d moved = smooth.points[i] - curve.points[i];
      moved -= moved.dot(t) * t;
      p.row(chain[i]) += moved.transpose();
    }
  }
}

// settle_creases: a vertex whose faces split into two groups with normals this far apart (degrees) lies on
// a crease; each side is fitted over the vertices within this fraction of `scale` of it (see below).
constexpr double kCreaseDeg = 60.0;
constexpr double kCreaseReach = 1.0;

/// Unit face normals of the current positions.
std::vector<Eigen::Vector3d> face_normals(const Vertices& p, const Faces& f) {
  std::vector<Eigen::Vector3d> normal(f.rows());
  for (int i = 0; i < static_cast<int>(f.rows()); ++i) normal[i] = doubled_area_vector(p, f, i).normalized();
  return normal;
}

/// The unit normals of the two sides of a crease through v (the mean normals of its faces grouped about
/// the two faces whose normals differ most), or false when they differ by less than kCreaseDeg.
bool crease_sides(const MeshTopology& topology, const std::vector<Eigen::Vector3d>& face_normal, int v,
                  Eigen::Vector3d& side_a, Eigen::Vector3d& side_b) {
  const int* begin = topology.faces_begin(v);
  const int* end = topology.faces_end(v);
  double lowest = 1.0;
  for (const int* f = begin; f != end; ++f)
    for (const int* g = f + 1; g != end; ++g)
      if (const double d = face_normal[*f].dot(face_normal[*g]); d < lowest) {
        lowest = d;
        side_a = face_normal[*f];
        side_b = face_normal[*g];
      }
  const double limit = std::cos(radians(kCreaseDeg));
  if (lowest > limit) return false;
  Eigen::Vector3d sum_a = Eigen::Vector3d::Zero(), sum_b = Eigen::Vector3d::Zero();
  for (const int* f = begin; f != end; ++f)
    (face_normal[*f].dot(side_a) >= face_normal[*f].dot(side_b) ? sum_a : sum_b) += face_normal[*f];
  side_a = sum_a.normalized();
  side_b = sum_b.normalized();
  return side_a.dot(side_b) <= limit;
}

/// The vertices on a crease moved onto the line where its two sides meet. The umbrella steps smooth a
/// crease vertex with the other crease vertices only, along the crease, and leave it most of its noise
/// along the bisector; each section across the crease is 1.4 times that longer or shorter (0.3 mm rms at
/// 0.5 mm of noise, up to a millimetre beyond a 90 deg edge). The sides themselves are smoothed as
/// surfaces, so each is fitted as a plane (its vertices' mean point and mean normal) over the side's
/// vertices within kCreaseReach `scale` of the crease vertex (those whose normals lie within 30 deg of
/// the side's), and the crease vertex moves to the nearest point of the two planes' line: across the
/// crease, not along it.
void settle_creases(Vertices& p, const Faces& f, const MeshTopology& topology, const Rings& rings,
                    const std::vector<int>& interior, double scale) {
  const std::vector<Eigen::Vector3d> face_normal = face_normals(p, f);
  std::vector<Eigen::Vector3d> normal(p.rows());
  vertex_normals(p, f, normal);
  std::vector<int> crease;
  std::vector<std::array<Eigen::Vector3d, 2>> sides;
  std::vector<char> on_crease(p.rows(), 0);
  for (int v : interior) {
    Eigen::Vector3d a, b;
    if (!crease_sides(topology, face_normal, v, a, b)) continue;
    crease.push_back(v);
    sides.push_back({a, b});
    on_crease[v] = 1;
  }
  const double reach2 = std::pow(kCreaseReach * scale, 2);
  std::vector<int> stamp(p.rows(), -1), queue;
  std::vector<Eigen::Vector3d> moved(crease.size());
  for (std::size_t k = 0; k < crease.size(); ++k) {
    const int v = crease[k];
    const Eigen::Vector3d here = p.row(v);
    std::array<Eigen::Vector3d, 2> point{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    std::array<Eigen::Vector3d, 2> plane = point;
    std::array<int, 2> count{0, 0};
    queue.assign(1, v);
    stamp[v] = static_cast<int>(k);
    for (std::size_t i = 0; i < queue.size(); ++i)
      for (int j = rings.offset[queue[i]]; j < rings.offset[queue[i] + 1]; ++j) {
        const int w = rings.neighbour[j];
        if (stamp[w] == static_cast<int>(k) || (p.row(w).transpose() - here).squaredNorm() > reach2) continue;
        stamp[w] = static_cast<int>(k);
        queue.push_back(w);
        if (on_crease[w]) continue;
        for (int s = 0; s < 2; ++s)
          if (normal[w].dot(sides[k][s]) >= kCreaseSideCos) {
            point[s] += p.row(w).transpose();
            plane[s] += normal[w];
            ++count[s];
          }
      }
    moved[k] = here;
    if (count[0] < 3 || count[1] < 3) continue;
    const Eigen::Vector3d na = plane[0].normalized(), nb = plane[1].normalized();
    const double c = na.dot(nb);
    const double a = na.dot(point[0] / count[0] - here), b = nb.dot(point[1] / count[1] - here);
    moved[k] = here + ((a - c * b) * na + (b - c * a) * nb) / (1.0 - c * c);
  }
  for (std::size_t k = 0; k < crease.size(); ++k) p.row(crease[k]) = moved[k].transpose();
}

double median_of(std::vector<double>& x) {
  if (x.empty()) return 0.0;
  std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
  return x[x.size() / 2];
}

}  // namespace

double median_edge_length(const Vertices& v, const Faces& f) {
  std::vector<double> length;
  length.reserve(f.rows());
  for (Eigen::Index i = 0; i < f.rows(); ++i) length.push_back((v.row(f(i, 0)) - v.row(f(i, 1))).norm());
  return median_of(length);
}

namespace {

/// The offset of v along its normal from the mean of its one-ring (each face's two other corners).
double umbrella_height(const Vertices& p, const Faces& f, const MeshTopology& topology, int v) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const int* face = topology.faces_begin(v); face != topology.faces_end(v); ++face, count += 2)
    for (int c = 0; c < 3; ++c)
      if (f(*face, c) != v) sum += p.row(f(*face, c)).transpose();
  return (sum / count - p.row(v).transpose()).dot(topology.vertex_normal(v));
}

}  // namespace

double estimate_noise(const Vertices& vertices, const Faces& faces, const MeshTopology& topology) {
  const int n = static_cast<int>(vertices.rows());
  const int stride = std::max(1, n / kNoiseSamples);
  std::vector<double> residual;
  residual.reserve(n / stride + 1);
  for (int v = 0; v < n; v += stride) {
    if (topology.on_boundary(v) || topology.faces_begin(v) == topology.faces_end(v)) continue;
    bool inner_ring = true;  // the ring's own heights are interior ones
    double sum = 0.0;
    int count = 0;
    for (const int* face = topology.faces_begin(v); face != topology.faces_end(v); ++face)
      for (int c = 0; c < 3; ++c) {
        const int w = faces(*face, c);
        if (w == v) continue;
        inner_ring = inner_ring && !topology.on_boundary(w);
        sum += umbrella_height(vertices, faces, topology, w);
        ++count;
      }
    if (inner_ring) residual.push_back(std::abs(umbrella_height(vertices, faces, topology, v) - sum / count));
  }
  return 1.4826 * median_of(residual) / kNoiseSpread;
}

MeasuringVertices smoothed_for_measuring(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                                         double scale) {
  MeasuringVertices out;
  out.vertices = vertices;
  out.noise = estimate_noise(vertices, faces, topology);
  const double noise = out.noise;
  const double h = median_edge_length(vertices, faces);
  const int pairs = h > 0.0 ? std::min(kMaxPairs, static_cast<int>(std::floor(std::pow(scale / h, 2)))) : 0;
  if (pairs == 0 || noise <= kNoiseFloorEdges * h) return out;
  out.smoothed = true;
  const Rings rings(faces, topology, vertices.rows());

  Vertices& p = out.vertices;
  smooth_boundary(p, boundary_chains(vertices, rings, topology), scale);
  std::vector<int> interior;
  for (int v = 0; v < static_cast<int>(vertices.rows()); ++v)
    if (!topology.on_boundary(v) && rings.offset[v] < rings.offset[v + 1]) interior.push_back(v);
  std::vector<double> step(interior.size());
  std::vector<Eigen::Vector3d> normal(vertices.rows());
  SideWeights side;
  for (int i = 0; i < pairs; ++i) {
    if (i % kPairsPerNormals == 0) {  // of the positions so far: the scan's own normals carry the noise
      vertex_normals(p, faces, normal);
      side_weights(rings, normal, interior, side);
    }
    umbrella_step(p, rings, side, normal, interior, kLambda, step);
    umbrella_step(p, rings, side, normal, interior, kMu, step);
  }
  settle_creases(p, faces, topology, rings, interior, scale);
  const double limit = kClampSigmas * noise;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const Eigen::RowVector3d moved = p.row(v) - vertices.row(v);
    if (moved.norm() > limit) p.row(v) = vertices.row(v) + moved * (limit / moved.norm());
  }
  return out;
}

namespace {

/// Arc length at each point of the polyline, from its first point.
std::vector<double> arc_lengths(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> s(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  return s;
}

/// The point at arc length `at` (clamped to the ends).
Eigen::Vector3d point_at(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& s, double at) {
  const auto it = std::upper_bound(s.begin(), s.end(), at);
  if (it == s.begin()) return p.front();
  if (it == s.end()) return p.back();
  const std::size_t i = static_cast<std::size_t>(it - s.begin());
  const double t = (at - s[i - 1]) / std::max(s[i] - s[i - 1], 1e-300);
  return p[i - 1] + t * (p[i] - p[i - 1]);
}

/// Indices of the corners of an open polyline (see kCurveCornerDeg): in each run of points whose
/// chords turn by more than the limit, the one that turns most.
std::vector<std::size_t> curve_corners(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& s,
                                       double scale) {
  const double limit = std::cos(radians(kCurveCornerDeg));
  std::vector<std::size_t> corners;
  double best = 1.0;
  std::size_t best_at = 0;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    double turn = 1.0;  // cosine of the turn; the ends of the curve are no corners
    if (s[i] >= scale && s[i] + scale <= s.back()) {
      const Eigen::Vector3d in = p[i] - point_at(p, s, s[i] - scale);
      const Eigen::Vector3d out = point_at(p, s, s[i] + scale) - p[i];
      turn = in.normalized().dot(out.normalized());
    }
    if (turn < limit && turn < best) {
      best = turn;
      best_at = i;
    }
    if (turn >= limit && best < 1.0) {
      corners.push_back(best_at);
      best = 1.0;
    }
  }
  if (best < 1.0) corners.push_back(best_at);
  return corners;
}

/// Points first..last smoothed with each other only (a Gaussian-weighted local line fit).
void smooth_piece(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& s, std::size_t first,
                  std::size_t last, double scale, std::vector<Eigen::Vector3d>& out) {
  const double sd = 0.5 * scale, reach = 1.5 * scale;
  std::size_t lo = first;
  for (std::size_t i = first; i <= last; ++i) {
    while (s[i] - s[lo] > reach) ++lo;
    double w0 = 0.0, w1 = 0.0, w2 = 0.0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();
    for (std::size_t j = lo; j <= last && s[j] - s[i] <= reach; ++j) {
      // Weighted by the curve length the point stands for (points of a section are unevenly spaced).
      const double span = s[std::min(j + 1, last)] - s[j > first ? j - 1 : first];
      const double d = s[j] - s[i];
      const double w = span * std::exp(-0.5 * d * d / (sd * sd));
      w0 += w;
      w1 += w * d;
      w2 += w * d * d;
      p0 += w * p[j];
      p1 += w * d * p[j];
    }
    const double det = w0 * w2 - w1 * w1;
    out[i] = det > 1e-12 * w0 * w0 * scale * scale ? Eigen::Vector3d((w2 * p0 - w1 * p1) / det) : p[i];
  }
}

}  // namespace

Polyline smoothed_curve(const Polyline& curve, double scale) {
  Polyline out = curve;
  if (curve.points.size() < 3) return out;
  // A closed curve is smoothed as an open one from its first point round to it (both ends fitted one-sided).
  const std::vector<Eigen::Vector3d>& p = curve.points;
  const std::vector<double> s = arc_lengths(p);
  std::vector<std::size_t> ends = curve_corners(p, s, scale);
  ends.insert(ends.begin(), 0);
  ends.push_back(p.size() - 1);
  for (std::size_t k = 0; k + 1 < ends.size(); ++k) smooth_piece(p, s, ends[k], ends[k + 1], scale, out.points);
  for (std::size_t k = 1; k + 1 < ends.size(); ++k) out.points[ends[k]] = p[ends[k]];  // the corners stay
  if (curve.closed) out.points.back() = out.points.front();
  return out;
}

}  // namespace freecover::surface_detail
