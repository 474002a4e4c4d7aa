#pragma once
/// Paper Section V: coverage patterns (raster, spiral, dual spiral) on the uv grid, mapped to 3D.

#include <freecover/surface/uv_grid.hpp>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace freecover {

enum class PatternKind { Raster, Spiral, DualSpiral };
/// Parses "raster" / "spiral" / "dual_spiral"; throws InvalidInputError otherwise.
PatternKind pattern_kind_from_string(const std::string& name);
const char* to_string(PatternKind kind);

struct PatternOptions {
  PatternKind kind = PatternKind::Raster;
  double spacing = 0.03;                    ///< omega, m in uv (= on the surface)
  std::optional<double> direction;          ///< raster start direction, rad from the +u axis; nullopt = auto
  double direction_step = 3.14159265358979323846 / 36.0;  ///< rad between tried start directions (5 deg)
};

/// One waypoint of the pattern UV and its Cartesian image H.
struct Waypoint {
  int cell = -1;                 ///< uv-cell index
  int pass = 0;                  ///< raster scan line or spiral turn
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();     ///< cell centre, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< h_i on the surface, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();///< b_i, unit, toward the tool
  int face = -1;
};

struct PatternResult {
  bool ok = false;
  std::string reason;              ///< why no single pattern covers the domain
  std::vector<Waypoint> waypoints;
  double direction = 0.0;          ///< rad, raster start direction used
  int passes = 0;
  int breaks = 0;                  ///< scan lines crossing the boundary more than twice, for the best direction
  std::vector<double> directions_tried;  ///< rad
};

/// Places the pattern on the grid. `connected(a, b)` says whether neighbouring cells a and b are
/// linked in the connectivity graph G; consecutive waypoints are always linked neighbours.
class PatternPlanner {
 public:
  PatternPlanner(const UvGrid& grid, std::vector<std::pair<int, int>> edges, const PatternOptions& options);
  PatternResult plan() const;

 private:
  const UvGrid& grid_;
  std::vector<std::pair<int, int>> edges_;
  PatternOptions options_;
};

}  // namespace freecover
