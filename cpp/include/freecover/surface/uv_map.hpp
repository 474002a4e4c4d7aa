#pragma once
/// Paper Section III-C: per-vertex (u, v) arc-length coordinates for SoT, SoR and SoTR surfaces.

#include <freecover/geometry/mesh_index.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace freecover {

/// The three surface types of the paper (Section III-A).
enum class SurfaceType {
  SoT,   ///< translation of curve C along axis A (S_f z)
  SoR,   ///< rotation of curve C about axis A (S_f z)
  SoTR,  ///< C swept along the curve U in the xy-plane of S_f, kept perpendicular to U
};

/// Parses "SoT" / "SoR" / "SoTR"; throws InvalidInputError otherwise.
SurfaceType surface_type_from_string(const std::string& name);
const char* to_string(SurfaceType type);

/// An ordered polyline on the mesh, metres, in the mesh's frame.
struct Curve {
  std::vector<Eigen::Vector3d> points;
  double length() const;
};

/// Curve C_0 where INTERFACES.md places it for `type` and S_f (`frame`, pose of S_f in the mesh frame),
/// ordered so that points.front() is the v = 0 end. Empty when the section misses the mesh.
Curve curve_c0(const MeshIndex& mesh, SurfaceType type, const Eigen::Isometry3d& frame);

/// Per-vertex (u, v) in metres, and what the user needs to judge the result.
struct UvMap {
  SurfaceType type = SurfaceType::SoT;
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();  ///< S_f in the mesh frame
  /// One row (u, v) per vertex, m; NaN for a vertex that no section from the start reaches (see warnings).
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> vertex_uv;
  /// SoR only (empty otherwise): per vertex the length 2 pi r after which u wraps around the axis, m.
  /// u = r phi runs over [0, 2 pi r) when the faces close around the axis, else over one interval
  /// (phi from below 0 to below 2 pi) cut in the widest angle the part leaves open.
  Eigen::VectorXd vertex_u_period;
  Curve c0;                        ///< curve C_0, v = 0 first
  std::vector<std::string> warnings;  ///< e.g. "curve C_0 is 12 mm long, the part is 400 mm tall"
};

/// Builds the uv map by sweeping the section of Section III-C over the mesh. Throws
/// InvalidInputError when the type and frame do not fit the mesh (the section misses the part,
/// uv folds); the message says what to change.
UvMap build_uv_map(const MeshIndex& mesh, SurfaceType type, const Eigen::Isometry3d& frame);

}  // namespace freecover
