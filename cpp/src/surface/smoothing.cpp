#include "surface/smoothing.hpp"

#include <Eigen/Geometry>  // cross()
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace freecover::surface_detail {

namespace {

// Taubin's pass-band pair (k_PB = 1 / lambda + 1 / mu ~ 0.1): what varies over more than about ten
// edges passes, the vertex-to-vertex zig-zag is damped.
constexpr double kLambda = 0.6307;
constexpr double kMu = -0.6732;
// Each lambda|mu pair diffuses about one edge; a cap keeps the cost linear on very fine meshes.
constexpr int kMaxPairs = 12;
// A boundary vertex where the edge turns by more than this is a corner of the outline, not noise
// (a 0.5 mm jitter on 2.5 mm edges turns it by about 20 deg).
constexpr double kCornerDeg = 45.0;

/// Area-weighted unit vertex normals of the current positions.
void vertex_normals(const Vertices& p, const Faces& f, std::vector<Eigen::Vector3d>& normal) {
  std::fill(normal.begin(), normal.end(), Eigen::Vector3d::Zero());
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    const Eigen::Vector3d a = p.row(f(i, 0));
    const Eigen::Vector3d n = (Eigen::Vector3d(p.row(f(i, 1))) - a).cross(Eigen::Vector3d(p.row(f(i, 2))) - a);
    for (int c = 0; c < 3; ++c) normal[f(i, c)] += n;
  }
  for (Eigen::Vector3d& n : normal)
    if (n.norm() > 0.0) n.normalize();
}

/// One umbrella step of `factor`, along the normals: p += factor ((mean of the one-ring - p) . n) n.
void umbrella_step(Vertices& p, const Faces& f, const std::vector<Eigen::Vector3d>& normal,
                   const std::vector<char>& fixed, double factor, Vertices& sum, std::vector<int>& count) {
  sum.setZero();
  std::fill(count.begin(), count.end(), 0);
  for (Eigen::Index i = 0; i < f.rows(); ++i)
    for (int c = 0; c < 3; ++c) {
      sum.row(f(i, c)) += p.row(f(i, (c + 1) % 3)) + p.row(f(i, (c + 2) % 3));
      count[f(i, c)] += 2;
    }
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    if (count[v] == 0 || fixed[v]) continue;
    const Eigen::Vector3d towards = sum.row(v).transpose() / count[v] - p.row(v).transpose();
    p.row(v) += factor * towards.dot(normal[v]) * normal[v].transpose();
  }
}

/// For each boundary vertex, its two neighbours along the boundary (edges used by one face), or -1.
std::vector<std::array<int, 2>> boundary_neighbours(const Vertices& vertices, const Faces& f,
                                                    const MeshTopology& topology) {
  const Eigen::Index n = vertices.rows();
  std::vector<std::array<int, 2>> out(n, {-1, -1});
  std::vector<int> around;
  for (int v = 0; v < static_cast<int>(n); ++v) {
    if (!topology.on_boundary(v)) continue;
    around.clear();
    for (const int* face = topology.faces_begin(v); face != topology.faces_end(v); ++face)
      for (int c = 0; c < 3; ++c)
        if (f(*face, c) == v) {
          around.push_back(f(*face, (c + 1) % 3));
          around.push_back(f(*face, (c + 2) % 3));
        }
    std::sort(around.begin(), around.end());
    int found = 0;
    for (std::size_t i = 0; i < around.size();) {
      std::size_t j = i + 1;
      while (j < around.size() && around[j] == around[i]) ++j;
      if (j - i == 1 && found < 2) out[v][found++] = around[i];
      i = j;
    }
    if (found < 2) {
      out[v] = {-1, -1};  // two boundary loops meet here: left alone
      continue;
    }
    // A corner of the outline (the edge turns by more than kCornerDeg) is a feature: left alone.
    const Eigen::Vector3d in = Eigen::Vector3d(vertices.row(v) - vertices.row(out[v][0])).normalized();
    const Eigen::Vector3d on = Eigen::Vector3d(vertices.row(out[v][1]) - vertices.row(v)).normalized();
    if (in.dot(on) < std::cos(kCornerDeg * 3.14159265358979323846 / 180.0)) out[v] = {-1, -1};
  }
  return out;
}

/// One step of `factor` along the boundary curves: the curve's own umbrella vector without its part
/// along the curve. A planar edge stays in its plane (both vectors lie in it) and no vertex slides
/// along the edge (which would shift its uv).
void boundary_step(Vertices& p, const std::vector<std::array<int, 2>>& along, double factor, Vertices& shift) {
  shift.setZero();
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const auto [a, b] = along[v];
    if (a < 0) continue;
    const Eigen::Vector3d pa = p.row(a), pb = p.row(b), pv = p.row(v);
    const Eigen::Vector3d towards = 0.5 * (pa + pb) - pv;
    const Eigen::Vector3d t = (pb - pa).normalized();
    shift.row(v) = factor * (towards - towards.dot(t) * t).transpose();
  }
  p += shift;
}

}  // namespace

double median_edge_length(const Vertices& v, const Faces& f) {
  std::vector<double> length;
  length.reserve(f.rows());
  for (Eigen::Index i = 0; i < f.rows(); ++i) length.push_back((v.row(f(i, 0)) - v.row(f(i, 1))).norm());
  if (length.empty()) return 0.0;
  std::nth_element(length.begin(), length.begin() + length.size() / 2, length.end());
  return length[length.size() / 2];
}

Vertices smoothed_for_measuring(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                                double scale) {
  const double h = median_edge_length(vertices, faces);
  const int pairs = h > 0.0 ? std::min(kMaxPairs, static_cast<int>(std::floor(std::pow(scale / h, 2)))) : 0;
  if (pairs == 0) return vertices;
  Vertices p = vertices, sum(vertices.rows(), 3);
  std::vector<int> count(vertices.rows());
  std::vector<Eigen::Vector3d> normal(vertices.rows());
  std::vector<char> fixed(vertices.rows());
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) fixed[v] = topology.on_boundary(static_cast<int>(v));
  const auto along = boundary_neighbours(vertices, faces, topology);
  for (int i = 0; i < pairs; ++i) {
    boundary_step(p, along, kLambda, sum);
    boundary_step(p, along, kMu, sum);
    vertex_normals(p, faces, normal);  // of the positions so far: the scan's own normals carry the noise
    umbrella_step(p, faces, normal, fixed, kLambda, sum, count);
    umbrella_step(p, faces, normal, fixed, kMu, sum, count);
  }
  return p;
}

}  // namespace freecover::surface_detail
