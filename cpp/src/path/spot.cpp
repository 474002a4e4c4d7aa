#include <freecover/path/spot.hpp>
#include "geometry/angle.hpp"

#include <cmath>

namespace freecover {

SpotFunction mesh_spot(const MeshIndex& mesh, int normal_sign, double max_distance) {
  return [&mesh, normal_sign, max_distance](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const Eigen::Vector3d axis = tcp.linear().col(2);
    const std::optional<SurfacePoint> hit = mesh.first_hit(tcp.translation(), axis, max_distance);
    if (!hit) return std::nullopt;
    return Spot{hit->point, normal_sign * mesh.surface_normal(hit->face, hit->barycentric), hit->distance};
  };
}

SpotFunction standoff_spot(double offset) {
  return [offset](const Eigen::Isometry3d& tcp) -> std::optional<Spot> {
    const Eigen::Vector3d axis = tcp.linear().col(2);
    return Spot{tcp.translation() + offset * axis, -axis, offset};
  };
}

double spot_tilt(const Eigen::Isometry3d& tcp, const Spot& spot) {
  return detail::angle_between(tcp.linear().col(2), -spot.normal);
}

}  // namespace freecover
