#pragma once
/// Paper Section III-D: a grid of du x dv cells on the uv domain, with barycentric lookup both ways.

#include <freecover/geometry/mesh_index.hpp>
#include <freecover/surface/uv_map.hpp>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

namespace freecover {

/// One uv-cell: centre (u_j, v_k) and the surface point there.
struct UvCell {
  int j = 0;                  ///< index along u: u = (j + 0.5) * du + u_min
  int k = 0;                  ///< index along v: v = (k + 0.5) * dv + v_min
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();      ///< centre, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< centre on the mesh, m, mesh frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); ///< unit normal toward the tool side, mesh frame: normal_sign * the area-weighted mean face normal over a disc of radius max(du, dv) about `point` (the paper's triangle normal on a mesh coarser than the cell)
  int face = -1;              ///< face containing the centre
};

/// The cells of a uv map whose centres lie inside the uv domain. A cell centre is inside when it
/// lies in the uv triangle of a usable face (folded, collapsed and unmapped faces are left out, see
/// UvMap::warnings). The grid copies what it needs: it keeps no reference to the mesh or the map, and
/// copies share their immutable data.
class UvGrid {
 public:
  /// Builds the grid. normal_sign = +1 keeps the mesh's winding normals as the tool side, -1 flips them.
  /// Throws InvalidInputError for non-positive or non-finite du, dv, a normal_sign other than +-1, a map
  /// made for another mesh, or cells so small that the grid would exceed 1e8 positions.
  UvGrid(const MeshIndex& mesh, const UvMap& map, double du, double dv, int normal_sign = +1);
  ~UvGrid();
  UvGrid(const UvGrid&);
  UvGrid& operator=(const UvGrid&);
  UvGrid(UvGrid&&) noexcept;
  UvGrid& operator=(UvGrid&&) noexcept;

  double du() const;  ///< m
  double dv() const;  ///< m
  const Eigen::Vector2d& uv_min() const;  ///< lower corner of the uv bounding box, m
  int num_u() const;  ///< grid positions along u: j in [0, num_u)
  int num_v() const;  ///< grid positions along v: k in [0, num_v)
  int size() const;   ///< number of cells (positions inside the domain)
  const std::vector<UvCell>& cells() const;
  const UvCell& cell(int index) const;
  /// Cell index at grid position (j, k), or -1 when that cell is not in the domain.
  int index(int j, int k) const;
  /// Index of the cell whose centre is nearest to uv (the cell containing uv), or -1 outside the grid.
  int cell_at(const Eigen::Vector2d& uv) const;
  /// Neighbouring cells present in the grid: 4 (edge) or 8 (edge and corner). On a full surface of
  /// rotation the last cell of a row also neighbours the first one across the seam phi = 0.
  std::vector<int> neighbours(int index, bool eight = false) const;
  /// Closed boundary polygons of the flattened uv domain, m: the outer one first, counter-clockwise, then
  /// the holes, clockwise; each polygon is listed once, without repeating its first point.
  const std::vector<std::vector<Eigen::Vector2d>>& boundary() const;

  /// uv -> surface: the face and barycentric point at uv, or nullopt outside the domain.
  std::optional<SurfacePoint> surface_at(const Eigen::Vector2d& uv) const;
  /// surface -> uv: barycentric interpolation of the vertex uv in `face` (unwrapped across the seam
  /// of a SoR). Throws InvalidInputError for a face index out of range.
  Eigen::Vector2d uv_of(int face, const Eigen::Vector3d& barycentric) const;
  /// The uv map the grid was built from.
  const UvMap& uv_map() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace freecover
