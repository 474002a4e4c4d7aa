// Paper Section III-D: cells of du x dv on the uv domain; uv -> surface by barycentric lookup in the
// uv triangles (a uniform bucket grid over the uv bounding box), surface -> uv by interpolation.
#include "freecover/surface/uv_grid.hpp"
#include "geometry/angle.hpp"

#include "freecover/error.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/uv_faces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace freecover {

using namespace surface_detail;

namespace {

constexpr double kInsideTolerance = 1e-9;  // barycentric slack so that a point on a shared edge is found
constexpr double kMaxPositions = 1e8;
// The cell normal averages the face normals over a disc of this many cells in radius (see DiscNormals).
constexpr double kNormalDiscCells = 1.5;

using detail::cross2;

/// Faces binned by their uv bounding boxes; each bin lists the faces that may contain its points.
class UvLocator {
 public:
  UvLocator(const UvFaces& uv, Eigen::Vector2d lo, Eigen::Vector2d hi) : uv_(uv), lo_(lo) {
    int usable = 0;
    for (char u : uv.usable) usable += u;
    const Eigen::Vector2d size = (hi - lo).cwiseMax(1e-12);
    // About one face per bin on average.
    const double bin = std::sqrt(size.x() * size.y() / std::max(usable, 1));
    bins_u_ = std::clamp(static_cast<int>(std::ceil(size.x() / bin)), 1, 1 << 14);
    bins_v_ = std::clamp(static_cast<int>(std::ceil(size.y() / bin)), 1, 1 << 14);
    inv_bin_ = {bins_u_ / size.x(), bins_v_ / size.y()};
    offsets_.assign(static_cast<std::size_t>(bins_u_) * bins_v_ + 1, 0);
    for_each_bin([&](int b, int) { ++offsets_[b + 1]; });
    for (std::size_t b = 1; b < offsets_.size(); ++b) offsets_[b] += offsets_[b - 1];
    faces_.resize(offsets_.back());
    std::vector<int> fill(offsets_.begin(), offsets_.end() - 1);
    for_each_bin([&](int b, int f) { faces_[fill[b]++] = f; });
  }

  /// The usable face whose uv triangle contains uv (the most interior one on a shared edge).
  std::optional<std::pair<int, Eigen::Vector3d>> locate(const Eigen::Vector2d& uv) const {
    const Eigen::Vector2d cell = (uv - lo_).cwiseProduct(inv_bin_);
    if (!(cell.x() >= 0 && cell.y() >= 0 && cell.x() <= bins_u_ && cell.y() <= bins_v_)) return std::nullopt;
    const int b = std::min(static_cast<int>(cell.x()), bins_u_ - 1) * bins_v_ + std::min(static_cast<int>(cell.y()), bins_v_ - 1);
    std::optional<std::pair<int, Eigen::Vector3d>> best;
    double best_margin = -kInsideTolerance;
    for (int i = offsets_[b]; i < offsets_[b + 1]; ++i) {
      const int f = faces_[i];
      const auto& q = uv_.corner_uv[f];
      const double area = cross2(q[1] - q[0], q[2] - q[0]);
      const Eigen::Vector3d w(cross2(q[1] - uv, q[2] - uv) / area, cross2(q[2] - uv, q[0] - uv) / area,
                              cross2(q[0] - uv, q[1] - uv) / area);
      if (w.minCoeff() >= best_margin) {
        best_margin = w.minCoeff();
        best = std::make_pair(f, w);
      }
    }
    return best;
  }

 private:
  template <class F>
  void for_each_bin(F&& visit) const {
    for (int f = 0; f < static_cast<int>(uv_.usable.size()); ++f) {
      if (!uv_.usable[f]) continue;
      const auto& q = uv_.corner_uv[f];
      Eigen::Vector2d a = q[0].cwiseMin(q[1]).cwiseMin(q[2]), b = q[0].cwiseMax(q[1]).cwiseMax(q[2]);
      a = (a - lo_).cwiseProduct(inv_bin_);
      b = (b - lo_).cwiseProduct(inv_bin_);
      const int i0 = std::clamp(static_cast<int>(a.x()), 0, bins_u_ - 1), i1 = std::clamp(static_cast<int>(b.x()), 0, bins_u_ - 1);
      const int k0 = std::clamp(static_cast<int>(a.y()), 0, bins_v_ - 1), k1 = std::clamp(static_cast<int>(b.y()), 0, bins_v_ - 1);
      for (int i = i0; i <= i1; ++i)
        for (int k = k0; k <= k1; ++k) visit(i * bins_v_ + k, f);
    }
  }

  const UvFaces& uv_;
  Eigen::Vector2d lo_;
  Eigen::Vector2d inv_bin_;
  int bins_u_ = 1, bins_v_ = 1;
  std::vector<int> offsets_;
  std::vector<int> faces_;
};

/// A directed uv edge between two corner keys (see boundary_loops); `corner` = 3 * face + corner of its start.
struct DirectedEdge {
  int from, to, corner;
};

/// The edges grouped by `key(edge)` in [0, num_keys), each group in input order (a counting sort):
/// group k is out[offsets[k] .. offsets[k + 1]).
template <class Key>
std::vector<DirectedEdge> group_by(const std::vector<DirectedEdge>& edges, int num_keys, Key key,
                                   std::vector<int>& offsets) {
  offsets.assign(static_cast<std::size_t>(num_keys) + 1, 0);
  for (const DirectedEdge& e : edges) ++offsets[key(e) + 1];
  for (int k = 0; k < num_keys; ++k) offsets[k + 1] += offsets[k];
  std::vector<DirectedEdge> out(edges.size());
  std::vector<int> fill(offsets.begin(), offsets.end() - 1);
  for (const DirectedEdge& e : edges) out[fill[key(e)]++] = e;
  return out;
}

/// The directed edges left when each one, in face order, cancels an earlier reverse copy of itself
/// (and a repeat in the same direction replaces the earlier one), grouped by start key, each group
/// ordered by end key.
std::vector<DirectedEdge> unpaired_edges(const std::vector<DirectedEdge>& edges, int num_keys,
                                         std::vector<int>& offsets) {
  // An edge and its reverse share their lower key: within one such group (a few edges) cancel in order.
  const std::vector<DirectedEdge> by_lower =
      group_by(edges, num_keys, [](const DirectedEdge& e) { return std::min(e.from, e.to); }, offsets);
  std::vector<DirectedEdge> left;
  left.reserve(edges.size());
  for (int k = 0; k < num_keys; ++k) {
    const std::size_t first = left.size();
    for (int i = offsets[k]; i < offsets[k + 1]; ++i) {
      const DirectedEdge& e = by_lower[i];
      const auto match = [&](int from, int to) {
        return std::find_if(left.begin() + first, left.end(),
                            [&](const DirectedEdge& l) { return l.from == from && l.to == to; });
      };
      if (const auto reverse = match(e.to, e.from); reverse != left.end())
        left.erase(reverse);
      else if (const auto same = match(e.from, e.to); same != left.end())
        same->corner = e.corner;
      else
        left.push_back(e);
    }
  }
  std::vector<DirectedEdge> by_start =
      group_by(left, num_keys, [](const DirectedEdge& e) { return e.from; }, offsets);
  for (int k = 0; k < num_keys; ++k)
    std::sort(by_start.begin() + offsets[k], by_start.begin() + offsets[k + 1],
              [](const DirectedEdge& l, const DirectedEdge& r) { return l.to < r.to; });
  return by_start;
}

/// Boundary loops of the usable uv triangles. An edge is inside the domain when two usable faces
/// share it with the same uv at both ends; a corner lifted across the SoR seam is a separate point.
/// Flat arrays indexed by corner key keep this linear in the mesh size (a tree of edges cost more
/// than all the cell lookups).
std::vector<std::vector<Eigen::Vector2d>> boundary_loops(const Faces& faces, const UvFaces& uv,
                                                         const VertexUv& vertex_uv) {
  // Corner key: vertex index, and whether the seam lifted it.
  const auto key = [&](int f, int c) {
    const int v = faces(f, c);
    return 2 * v + (uv.corner_uv[f][c].x() != vertex_uv(v, 0) ? 1 : 0);
  };
  const int num_keys = 2 * static_cast<int>(vertex_uv.rows());
  // Directed edges in the uv orientation of the domain; an edge cancels against its reverse.
  std::vector<DirectedEdge> edges;
  edges.reserve(3 * static_cast<std::size_t>(faces.rows()));
  for (int f = 0; f < static_cast<int>(faces.rows()); ++f) {
    if (!uv.usable[f]) continue;
    for (int c = 0; c < 3; ++c) {
      const int from = uv.orientation > 0 ? c : (c + 1) % 3;
      const int to = uv.orientation > 0 ? (c + 1) % 3 : c;
      edges.push_back({key(f, from), key(f, to), 3 * f + from});
    }
  }
  std::vector<int> offsets;
  const std::vector<DirectedEdge> next = unpaired_edges(edges, num_keys, offsets);

  // Follow the edges from the lowest start key left, each time taking the first edge left at the end key.
  std::vector<int> cursor(offsets.begin(), offsets.end() - 1);  // first edge not yet followed, per start key
  const auto first_left = [&](int k) { return cursor[k] < offsets[k + 1] ? cursor[k] : -1; };
  std::vector<std::vector<Eigen::Vector2d>> loops;
  for (int start = 0; start < num_keys; ++start) {
    while (first_left(start) >= 0) {
      std::vector<Eigen::Vector2d> loop;
      for (int i = first_left(start); i >= 0;) {
        const DirectedEdge& e = next[i];
        loop.push_back(uv.corner_uv[e.corner / 3][e.corner % 3]);
        ++cursor[e.from];
        if (e.to == start) break;
        i = first_left(e.to);
      }
      loops.push_back(std::move(loop));
    }
  }
  const auto signed_area = [](const std::vector<Eigen::Vector2d>& p) {
    double a = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) a += cross2(p[i], p[(i + 1) % p.size()]);
    return 0.5 * a;
  };
  std::sort(loops.begin(), loops.end(),
            [&](const auto& l, const auto& r) { return std::abs(signed_area(l)) > std::abs(signed_area(r)); });
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const bool want_ccw = i == 0;
    if ((signed_area(loops[i]) > 0.0) != want_ccw) std::reverse(loops[i].begin(), loops[i].end());
  }
  return loops;
}

/// The cell normal: the area-weighted mean of the face normals over a disc of radius `radius` (m)
/// about the cell centre (the faces whose centroid lies in it, found by walking out from the cell's
/// face; the cell's own face always counts). On a scan a face normal jitters by degrees (0.3 mm of
/// noise on 2.5 mm edges tilts faces by about 10 deg). The area-weighted sum over a patch depends on
/// its rim only (it is half the loop integral of x cross dx), so what is left of the noise is that of
/// the rim's vertices, over the lever of the radius: it falls as radius^-1.5. Next to a sharp edge the
/// disc reaches across it and the normal leans toward the other side, the more the nearer the edge
/// (smoothly: about 4 deg per mm of the centre's offset at half a radius from a 90 deg edge, for a
/// radius of 1 cm, and 1 / radius). So the radius is 1.5 cells (kNormalDiscCells): at 0.5 mm of noise
/// on 2.5 mm edges the normals next to a 90 deg edge were 4.2-6.0 deg off the clean mesh's with one
/// cell, 2.9-4.2 deg with 1.5 (noise_test.cpp), while the normal of a smooth part changes by only
/// (radius / curvature radius)^2. On a mesh coarser than the cell the disc holds the cell's face
/// alone: the paper's triangle normal.
class DiscNormals {
 public:
  DiscNormals(const Vertices& vertices, const Faces& faces, const std::vector<Eigen::Vector3d>& face_normals)
      : faces_(faces), topology_(vertices, faces), centroid_(faces.rows()), weighted_(faces.rows()),
        stamp_(faces.rows(), -1) {
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      centroid_[f] = (vertices.row(faces(f, 0)) + vertices.row(faces(f, 1)) + vertices.row(faces(f, 2))).transpose() / 3.0;
      weighted_[f] = topology_.face_area(static_cast<int>(f)) * face_normals[f];
    }
  }

  Eigen::Vector3d at(int cell, int face, const Eigen::Vector3d& centre, double radius) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const double r2 = radius * radius;
    queue_.assign(1, face);
    stamp_[face] = cell;
    for (std::size_t i = 0; i < queue_.size(); ++i) {
      const int f = queue_[i];
      sum += weighted_[f];
      for (int c = 0; c < 3; ++c) {
        const int v = faces_(f, c);
        for (const int* g = topology_.faces_begin(v); g != topology_.faces_end(v); ++g) {
          if (stamp_[*g] == cell) continue;
          stamp_[*g] = cell;
          if ((centroid_[*g] - centre).squaredNorm() <= r2) queue_.push_back(*g);
        }
      }
    }
    return sum.norm() > 0.0 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d(weighted_[face].normalized());
  }

 private:
  const Faces& faces_;
  MeshTopology topology_;
  std::vector<Eigen::Vector3d> centroid_;
  std::vector<Eigen::Vector3d> weighted_;  // area x unit normal of each face
  std::vector<int> stamp_;  // the last cell that visited each face
  std::vector<int> queue_;
};

}  // namespace

/// What copies of a grid share: immutable after construction.
struct GridData {
  GridData(const MeshIndex& mesh, const UvMap& uv_map)
      : map(uv_map),
        vertices(mesh.vertices()),
        faces(mesh.faces()),
        uv(classify_uv_faces(vertices, faces, map.vertex_uv, map.vertex_u_period)) {}
  UvMap map;
  Vertices vertices;
  Faces faces;
  UvFaces uv;
  std::vector<Eigen::Vector3d> face_normals;
  std::optional<UvLocator> locator;
};

struct UvGrid::Impl {
  std::shared_ptr<const GridData> data;
  double du = 0, dv = 0;
  Eigen::Vector2d uv_min = Eigen::Vector2d::Zero();
  int num_u = 0, num_v = 0;
  std::vector<UvCell> cells;
  std::vector<int> index;  // num_u * num_v, -1 outside the domain
  std::vector<std::vector<Eigen::Vector2d>> boundary;
  std::vector<int> seam_next;  // SoR rows that close around the axis: per cell, the cell across the seam (+u), or -1
  std::vector<int> seam_prev;  // ... (-u)

  int at(int j, int k) const {
    return (j < 0 || k < 0 || j >= num_u || k >= num_v) ? -1 : index[static_cast<std::size_t>(j) * num_v + k];
  }
  void link_seam();
};

namespace {

void check_cell_size(double d, const char* name) {
  if (!(std::isfinite(d) && d > 0.0))
    throw InvalidInputError(std::string("uv grid: cell size ") + name + " must be positive and finite, got " +
                            std::to_string(d));
}

}  // namespace

UvGrid::UvGrid(const MeshIndex& mesh, const UvMap& map, double du, double dv, int normal_sign)
    : impl_(std::make_unique<Impl>()) {
  check_cell_size(du, "du");
  check_cell_size(dv, "dv");
  if (normal_sign != 1 && normal_sign != -1)
    throw InvalidInputError("uv grid: normal_sign must be +1 or -1, got " + std::to_string(normal_sign));
  if (map.vertex_uv.rows() != mesh.vertices().rows())
    throw InvalidInputError("uv grid: the uv map has " + std::to_string(map.vertex_uv.rows()) +
                            " vertices but the mesh has " + std::to_string(mesh.vertices().rows()));
  auto data = std::make_shared<GridData>(mesh, map);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (!data->uv.usable[f]) continue;
    for (const Eigen::Vector2d& q : data->uv.corner_uv[f]) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (!lo.allFinite()) throw InvalidInputError("uv grid: the uv map has no usable face (see its warnings)");
  data->face_normals.resize(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) data->face_normals[f] = normal_sign * mesh.face_normal(f);
  data->locator.emplace(data->uv, lo, hi);

  Impl& g = *impl_;
  g.du = du;
  g.dv = dv;
  g.uv_min = lo;
  const double positions = std::ceil((hi.x() - lo.x()) / du) * std::ceil((hi.y() - lo.y()) / dv);
  if (positions > kMaxPositions)
    throw InvalidInputError("uv grid: cells of " + std::to_string(du) + " x " + std::to_string(dv) +
                            " m give " + std::to_string(positions) + " grid positions: choose larger cells");
  g.num_u = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / du)));
  g.num_v = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / dv)));
  g.index.assign(static_cast<std::size_t>(g.num_u) * g.num_v, -1);
  DiscNormals disc(data->vertices, data->faces, data->face_normals);
  const double radius = kNormalDiscCells * std::max(du, dv);
  for (int j = 0; j < g.num_u; ++j)
    for (int k = 0; k < g.num_v; ++k) {
      const Eigen::Vector2d centre = lo + Eigen::Vector2d((j + 0.5) * du, (k + 0.5) * dv);
      const auto hit = data->locator->locate(centre);
      if (!hit) continue;
      const auto [f, w] = *hit;
      UvCell cell;
      cell.j = j;
      cell.k = k;
      cell.uv = centre;
      cell.face = f;
      for (int c = 0; c < 3; ++c) cell.point += w[c] * Eigen::Vector3d(data->vertices.row(data->faces(f, c)));
      cell.normal = disc.at(static_cast<int>(g.cells.size()), f, cell.point, radius);
      g.index[static_cast<std::size_t>(j) * g.num_v + k] = static_cast<int>(g.cells.size());
      g.cells.push_back(cell);
    }
  g.boundary = boundary_loops(data->faces, data->uv, data->map.vertex_uv);
  g.data = std::move(data);
  g.link_seam();
}

void UvGrid::Impl::link_seam() {
  seam_next.assign(cells.size(), -1);
  seam_prev.assign(cells.size(), -1);
  const UvMap& map = data->map;
  if (map.type != SurfaceType::SoR || map.vertex_u_period.size() == 0) return;
  const Eigen::Isometry3d to_sf = map.frame.inverse();
  for (int k = 0; k < num_v; ++k) {
    int first = -1, last = -1;
    for (int j = 0; j < num_u && first < 0; ++j) first = at(j, k);
    for (int j = num_u - 1; j >= 0 && last < 0; --j) last = at(j, k);
    if (first < 0 || first == last) continue;
    // The row closes around the axis when the step from its last cell round to its first one is no
    // longer than two cells (the circle's length is rarely a whole number of cells).
    const double r = (to_sf * cells[last].point).head<2>().norm();
    const double period = 2.0 * 3.14159265358979323846 * r;
    if (cells[first].uv.x() + period - cells[last].uv.x() <= 2.0 * du) {
      seam_next[last] = first;
      seam_prev[first] = last;
    }
  }
}

UvGrid::~UvGrid() = default;
UvGrid::UvGrid(const UvGrid& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
UvGrid& UvGrid::operator=(const UvGrid& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
UvGrid::UvGrid(UvGrid&&) noexcept = default;
UvGrid& UvGrid::operator=(UvGrid&&) noexcept = default;

double UvGrid::du() const { return impl_->du; }
double UvGrid::dv() const { return impl_->dv; }
const Eigen::Vector2d& UvGrid::uv_min() const { return impl_->uv_min; }
int UvGrid::num_u() const { return impl_->num_u; }
int UvGrid::num_v() const { return impl_->num_v; }
int UvGrid::size() const { return static_cast<int>(impl_->cells.size()); }
const std::vector<UvCell>& UvGrid::cells() const { return impl_->cells; }

const UvCell& UvGrid::cell(int index) const {
  if (index < 0 || index >= size())
    throw InvalidInputError("uv grid: cell index " + std::to_string(index) + " outside [0, " + std::to_string(size()) + ")");
  return impl_->cells[index];
}

int UvGrid::index(int j, int k) const { return impl_->at(j, k); }

int UvGrid::cell_at(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d g = (uv - impl_->uv_min).cwiseQuotient(Eigen::Vector2d(impl_->du, impl_->dv));
  if (!(g.x() >= 0.0 && g.y() >= 0.0)) return -1;
  return impl_->at(static_cast<int>(std::min(g.x(), 1e9)), static_cast<int>(std::min(g.y(), 1e9)));
}

std::vector<int> UvGrid::neighbours(int index, bool eight) const {
  const UvCell& c = cell(index);
  const Impl& g = *impl_;
  std::vector<int> out;
  const auto add = [&](int n) {
    if (n >= 0 && n != index && std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  };
  const auto across_seam = [&](int n, int dk) {  // the cell across the seam, dk rows away
    if (n < 0) return -1;
    if (dk == 0) return n;
    const int k = g.cells[n].k + dk;
    return g.at(g.cells[n].j, k) >= 0 ? g.at(g.cells[n].j, k) : -1;
  };
  for (int dj = -1; dj <= 1; ++dj)
    for (int dk = -1; dk <= 1; ++dk) {
      if ((dj == 0 && dk == 0) || (!eight && dj != 0 && dk != 0)) continue;
      const int direct = g.at(c.j + dj, c.k + dk);
      if (direct >= 0)
        add(direct);
      else if (dj == 1)
        add(across_seam(g.seam_next[index], dk));
      else if (dj == -1)
        add(across_seam(g.seam_prev[index], dk));
    }
  return out;
}

const std::vector<std::vector<Eigen::Vector2d>>& UvGrid::boundary() const { return impl_->boundary; }

std::optional<SurfacePoint> UvGrid::surface_at(const Eigen::Vector2d& uv) const {
  const GridData& d = *impl_->data;
  const auto hit = d.locator->locate(uv);
  if (!hit) return std::nullopt;
  SurfacePoint p;
  p.face = hit->first;
  p.barycentric = hit->second;
  for (int c = 0; c < 3; ++c) p.point += p.barycentric[c] * Eigen::Vector3d(d.vertices.row(d.faces(p.face, c)));
  return p;
}

Eigen::Vector2d UvGrid::uv_of(int face, const Eigen::Vector3d& barycentric) const {
  const GridData& d = *impl_->data;
  if (face < 0 || face >= static_cast<int>(d.faces.rows()))
    throw InvalidInputError("uv_of: face " + std::to_string(face) + " outside [0, " + std::to_string(d.faces.rows()) + ")");
  const auto& q = d.uv.corner_uv[face];
  return barycentric[0] * q[0] + barycentric[1] * q[1] + barycentric[2] * q[2];
}

const UvMap& UvGrid::uv_map() const { return impl_->data->map; }

}  // namespace freecover
