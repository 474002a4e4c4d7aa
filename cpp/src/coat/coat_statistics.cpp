#include "freecover/coat/coat_simulator.hpp"

#include "freecover/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace freecover {

namespace {

double squared_distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace

std::vector<char> vertices_inside_band(const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& vertex_uv,
                                       const std::vector<std::vector<Eigen::Vector2d>>& boundary, double band) {
  std::vector<char> inside(static_cast<size_t>(vertex_uv.rows()), 0);
  const double band2 = band * band;
  for (Eigen::Index i = 0; i < vertex_uv.rows(); ++i) {
    const Eigen::Vector2d p = vertex_uv.row(i).transpose();
    if (!p.allFinite()) continue;
    bool far = true;
    for (const auto& polygon : boundary) {
      for (size_t e = 0; e < polygon.size() && far; ++e)
        far = squared_distance_to_segment(p, polygon[e], polygon[(e + 1) % polygon.size()]) >= band2;
      if (!far) break;
    }
    inside[static_cast<size_t>(i)] = far ? 1 : 0;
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
