#include "surface/uv_faces.hpp"
#include "geometry/angle.hpp"
#include "surface/mesh_topology.hpp"

#include <algorithm>
#include <cmath>

namespace freecover::surface_detail {

namespace {

// A face whose uv area falls under this fraction of its real area has been squashed by the map:
// the uv maps here preserve area (det = 1), so a healthy face keeps a ratio near 1.
constexpr double kCollapsedRatio = 1e-3;

using detail::cross2;

std::array<Eigen::Vector2d, 3> corner_uv(const Faces& faces, const VertexUv& uv, const Eigen::VectorXd& period,
                                         int f) {
  std::array<Eigen::Vector2d, 3> corners;
  for (int c = 0; c < 3; ++c) corners[c] = uv.row(faces(f, c)).transpose();
  if (period.size() == 0) return corners;
  double lo = 1.0, hi = 0.0;  // position of each corner around the axis, in turns
  for (int c = 0; c < 3; ++c) {
    const double p = period[faces(f, c)];
    if (p <= 0.0) continue;  // on the axis: u = 0 whatever phi
    lo = std::min(lo, corners[c].x() / p);
    hi = std::max(hi, corners[c].x() / p);
  }
  if (hi - lo <= 0.5) return corners;
  for (int c = 0; c < 3; ++c) {
    const double p = period[faces(f, c)];
    if (p > 0.0 && corners[c].x() / p < 0.5) corners[c].x() += p;
  }
  return corners;
}

}  // namespace

UvFaces classify_uv_faces(const Vertices& vertices, const Faces& faces, const VertexUv& vertex_uv,
                          const Eigen::VectorXd& u_period) {
  const int num_faces = static_cast<int>(faces.rows());
  UvFaces out;
  out.corner_uv.resize(num_faces);
  out.usable.assign(num_faces, 0);
  std::vector<double> signed_area(num_faces, 0.0), real_area(num_faces, 0.0);
  double total_signed = 0.0;
  for (int f = 0; f < num_faces; ++f) {
    out.corner_uv[f] = corner_uv(faces, vertex_uv, u_period, f);
    const auto& q = out.corner_uv[f];
    signed_area[f] = 0.5 * cross2(q[1] - q[0], q[2] - q[0]);
    real_area[f] = 0.5 * doubled_area_vector(vertices, faces, f).norm();
    if (std::isfinite(signed_area[f])) total_signed += signed_area[f];
  }
  out.orientation = total_signed < 0.0 ? -1 : 1;
  for (int f = 0; f < num_faces; ++f) {
    const double oriented = out.orientation * signed_area[f];
    const bool bad_fold = oriented < 0.0;
    const bool bad_collapse = !bad_fold && oriented < kCollapsedRatio * real_area[f];
    if (!std::isfinite(signed_area[f])) {
      ++out.unmapped;
    } else if (bad_fold || bad_collapse) {
      ++(bad_fold ? out.folded : out.collapsed);
      if (out.first_bad < 0) out.first_bad = f;
    } else {
      out.usable[f] = 1;
      out.uv_area += oriented;
      continue;
    }
    out.unusable_area += real_area[f];
  }
  return out;
}

}  // namespace freecover::surface_detail
