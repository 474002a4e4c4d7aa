#pragma once
// The uv triangles of a uv map: corner uv (unwrapped across the seam of a surface of rotation),
// orientation and which faces can be used for lookups (private to surface/).
#include <freecover/geometry/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <array>
#include <vector>

namespace freecover::surface_detail {

using VertexUv = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct UvFaces {
  std::vector<std::array<Eigen::Vector2d, 3>> corner_uv;  ///< per face, m
  std::vector<char> usable;  ///< finite, oriented like the majority, not collapsed
  int orientation = 1;       ///< sign of the uv area of most of the surface
  int unmapped = 0;          ///< faces with a vertex no section reached
  int folded = 0;            ///< faces whose uv orientation is opposite to the majority
  int collapsed = 0;         ///< faces whose uv area is under 1e-3 of their real area
  int first_bad = -1;        ///< index of one folded or collapsed face
  double unusable_area = 0;  ///< real area of the faces not usable, m^2
  double uv_area = 0;        ///< total |uv area| of the usable faces, m^2
};

/// Corner uv of every face. `u_period` (empty unless the surface is one of rotation) gives per
/// vertex the length 2 pi r after which u wraps: a face whose corners straddle the seam phi = 0
/// gets its corners on the small-phi side lifted by one period, so it is not torn across the domain.
UvFaces classify_uv_faces(const Vertices& vertices, const Faces& faces, const VertexUv& vertex_uv,
                          const Eigen::VectorXd& u_period);

}  // namespace freecover::surface_detail
