#include "freecover/coat/coat_simulator.hpp"

#include "freecover/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace freecover {

namespace {

double squared_distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

/// The uv boundary's edges binned on a grid of square buckets: each edge is in every bucket that its
/// box, grown by the band, touches, so a point can lie within the band only of the edges in its bucket.
class BoundaryBuckets {
 public:
  BoundaryBuckets(const std::vector<std::vector<Eigen::Vector2d>>& boundary, double band) {
    for (const auto& polygon : boundary)
      for (size_t e = 0; e < polygon.size(); ++e) edges_.emplace_back(polygon[e], polygon[(e + 1) % polygon.size()]);
    if (edges_.empty()) return;
    const double grow = 1.001 * std::max(band, 0.0) + 1e-12;  // beyond the band, so rounding loses no edge
    for (const auto& edge : edges_) {  // each vertex starts an edge
      box_.extend(edge.first - Eigen::Vector2d::Constant(grow));
      box_.extend(edge.first + Eigen::Vector2d::Constant(grow));
    }
    constexpr double kMaxBucketsPerSide = 256;
    size_ = std::max({band, box_.sizes().maxCoeff() / kMaxBucketsPerSide, 1e-9});
    cols_ = column(box_.max().x()) + 1;
    rows_ = row(box_.max().y()) + 1;
    buckets_.resize(static_cast<size_t>(cols_ * rows_));
    for (size_t e = 0; e < edges_.size(); ++e) {
      const Eigen::Vector2d lo = edges_[e].first.cwiseMin(edges_[e].second).array() - grow;
      const Eigen::Vector2d hi = edges_[e].first.cwiseMax(edges_[e].second).array() + grow;
      for (int r = row(lo.y()); r <= row(hi.y()); ++r)
        for (int c = column(lo.x()); c <= column(hi.x()); ++c) buckets_[static_cast<size_t>(r * cols_ + c)].push_back(e);
    }
  }

  /// True where p lies closer than sqrt(band2) (m) to an edge.
  bool near(const Eigen::Vector2d& p, double band2) const {
    if (edges_.empty() || !box_.contains(p)) return false;
    for (size_t e : buckets_[static_cast<size_t>(row(p.y()) * cols_ + column(p.x()))])
      if (squared_distance_to_segment(p, edges_[e].first, edges_[e].second) < band2) return true;
    return false;
  }

 private:
  int column(double x) const { return std::clamp(static_cast<int>((x - box_.min().x()) / size_), 0, std::max(cols_ - 1, 0)); }
  int row(double y) const { return std::clamp(static_cast<int>((y - box_.min().y()) / size_), 0, std::max(rows_ - 1, 0)); }

  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> edges_;
  Eigen::AlignedBox2d box_;
  double size_ = 1;  // m, a bucket's side
  int cols_ = 0, rows_ = 0;
  std::vector<std::vector<size_t>> buckets_;
};

}  // namespace

std::vector<char> vertices_inside_band(const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& vertex_uv,
                                       const std::vector<std::vector<Eigen::Vector2d>>& boundary, double band) {
  const BoundaryBuckets buckets(boundary, band);
  std::vector<char> inside(static_cast<size_t>(vertex_uv.rows()), 0);
  for (Eigen::Index i = 0; i < vertex_uv.rows(); ++i) {
    const Eigen::Vector2d p = vertex_uv.row(i).transpose();
    inside[static_cast<size_t>(i)] = p.allFinite() && !buckets.near(p, band * band) ? 1 : 0;
  }
  return inside;
}

CoatStats coat_statistics(const MeshIndex& mesh, const Eigen::VectorXd& thickness, const std::vector<char>& counted) {
  const Vertices& v = mesh.vertices();
  const Faces& f = mesh.faces();
  Eigen::VectorXd area = Eigen::VectorXd::Zero(v.rows());
  for (int i = 0; i < mesh.num_faces(); ++i)
    for (int c = 0; c < 3; ++c) area[f(i, c)] += face_area(v, f, i) / 3.0;
  return coat_statistics(thickness, area, counted);
}

CoatStats coat_statistics(const Eigen::VectorXd& thickness, const Eigen::VectorXd& area, const std::vector<char>& counted) {
  const Eigen::Index n = area.size();
  if (thickness.size() != n || counted.size() != static_cast<size_t>(n))
    throw InvalidInputError("coat_statistics: thickness, area and counted need one entry per sample (" +
                            std::to_string(n) + ")");
  CoatStats s;
  double sum = 0;
  s.min_um = std::numeric_limits<double>::infinity();
  s.max_um = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!counted[i]) continue;
    s.area_m2 += area[i];
    sum += area[i] * thickness[i];
    s.min_um = std::min(s.min_um, thickness[i]);
    s.max_um = std::max(s.max_um, thickness[i]);
  }
  if (s.area_m2 <= 0) return CoatStats{};
  s.mean_um = sum / s.area_m2;
  double var = 0, within = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!counted[i]) continue;
    const double d = thickness[i] - s.mean_um;
    var += area[i] * d * d;
    if (std::abs(d) <= 0.1 * s.mean_um) within += area[i];
  }
  s.std_um = std::sqrt(var / s.area_m2);
  s.cv = s.mean_um > 0 ? s.std_um / s.mean_um : 0.0;
  s.within_10pct = within / s.area_m2;
  return s;
}

}  // namespace freecover
