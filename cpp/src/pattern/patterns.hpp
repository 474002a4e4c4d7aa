#pragma once
// The pattern generators on a CellDomain: the raster start-direction test, the raster (split into
// monotone pieces when no direction passes the test) and the Archimedean (dual) spiral.

#include "pattern/cell_domain.hpp"

#include <freecover/pattern/pattern_planner.hpp>

#include <Eigen/Core>
#include <vector>

namespace freecover::pattern_detail {

/// A stretch of one scan line inside the domain, by the coordinate t along the line, m.
struct Run {
  double t_min = 0.0;
  double t_max = 0.0;
};

/// Scan lines of one direction and their runs: line i is (first_offset + i * spacing) * across + t * along.
struct LineScan {
  DirectionCheck check;
  Eigen::Vector2d along = Eigen::Vector2d::UnitX();   ///< unit, the scan direction
  Eigen::Vector2d across = Eigen::Vector2d::UnitY();  ///< unit, along + 90 deg
  double first_offset = 0.0;                          ///< m, offset of line 0 along `across`
  double spacing = 0.0;                               ///< m
  std::vector<std::vector<Run>> runs;                 ///< per line, sorted by t

  Eigen::Vector2d point(int line, double t) const {
    return (first_offset + line * spacing) * across + t * along;
  }
};

/// Number of scan lines `spacing` apart that cover the domain in `direction` (cheap: no runs).
int count_lines(const CellDomain& domain, double spacing, double direction);

/// The start-direction test: lines `spacing` apart across the domain, centred on it so that every cell
/// lies within spacing / 2 of a line. A run is a connected set of cells within spacing / 2 of the line
/// (connected through cells at most one more cell away, so that a boundary's staircase does not cut it).
LineScan scan_direction(const CellDomain& domain, double spacing, double direction);

/// Cells of a raster along `scan`, in order. Lines with one run each form a piece rastered back and
/// forth; where the number of runs changes the domain is split, and pieces are linked nearest first.
struct RasterSteps {
  std::vector<Step> steps;
  int passes = 0;
  int pieces = 0;
  int detours = 0;
};
RasterSteps raster_steps(const CellDomain& domain, const LineScan& scan);

/// Cells of an Archimedean spiral r = spacing * phi / (2 pi) about the domain's centroid, traced outward
/// until it has passed every cell; with `dual`, in along one arm and out along the interleaved one
/// (each arm 2 * spacing between its turns). One pass per turn.
struct SpiralSteps {
  std::vector<Step> steps;
  int passes = 0;
  int breaks = 0;
  int detours = 0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< uv, m
};
SpiralSteps spiral_steps(const CellDomain& domain, double spacing, bool dual);

}  // namespace freecover::pattern_detail
