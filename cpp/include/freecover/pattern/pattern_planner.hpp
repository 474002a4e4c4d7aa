#pragma once
/// Paper Section V: coverage patterns (raster, spiral, dual spiral) on the uv grid, mapped to 3D.

#include <freecover/surface/uv_grid.hpp>

#include <Eigen/Core>
#include <limits>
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
  double spacing = 0.03;                    ///< omega, m in uv (= on the surface); at least min(du, dv)
  std::optional<double> direction;          ///< raster start direction, rad from the +u axis; nullopt = auto
  double direction_step = 3.14159265358979323846 / 36.0;  ///< rad between tried start directions (5 deg)
  double run_out = 0.0;  ///< m, the overshoot the path will add past both ends of each pass (add_overshoot),
                         ///< sprayed and so counted in the coverage check, along the pass's end direction in uv;
                         ///< an end is lengthened by up to 2 spacings more where that covers cells beside it (Waypoint::run_out)
};

/// One waypoint of the pattern UV and its Cartesian image H.
struct Waypoint {
  int cell = -1;                 ///< uv-cell index
  int pass = 0;                  ///< raster scan line or spiral turn, numbered in the order they are travelled
  /// cell centre, m; in a plan on the Continuation variant, where the cell's node aims (uv, point,
  /// normal and face of the point its tool axis meets, inside the cell)
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< h_i on the surface, m, frame of the grid's cells
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();///< b_i, unit, toward the tool
  int face = -1;
  bool connecting = false;       ///< on a move from one pass to the next (it carries that next pass's number)
  bool off_part = false;         ///< a pass's overshoot past the part's edge (cell = -1, spray on unless connecting): spot-speed,
                                 ///< tilt and coverage checks skip it
  bool run_up = false;           ///< on the spray-off stretch past a lead-in or run-out (add_overshoot; connecting and
                                 ///< off_part too) where the spot comes up to speed or slows down
  /// On a pass end where the spray stops: m (in uv, = on the surface) its run-out or lead-in must reach
  /// past it along the pass, at least PatternOptions::run_out; longer where Stage C needs it to cover a
  /// ragged boundary's cells beside the pass's line. 0 elsewhere.
  double run_out = 0.0;
  /// On a pass end: m (in uv) of its run-out or lead-in, from the end, with the spray on (add_overshoot turns it
  /// off beyond: spray-off motion, free to lean); less than run_out on a lone step's ends (pattern_detail::
  /// trim_lone_sprays), which spray across their own cell and no farther than the coverage needs. Infinite
  /// elsewhere: all of the run-out, however far Stage D runs it out.
  double spray_out = std::numeric_limits<double>::infinity();
  /// On a pass end where the spray stops: the pass's own line there, the chord from a cell up to two back to
  /// this one over their centres, before Stage D aims the waypoints inside their cells: m, in the frame of
  /// `point` and in uv. add_overshoot runs out along it, as Stage C's coverage counts. Zero elsewhere.
  Eigen::Vector3d line_chord = Eigen::Vector3d::Zero();
  Eigen::Vector2d line_chord_uv = Eigen::Vector2d::Zero();
};

/// Added to omega / 2 in the coverage check, m: half a cell diagonal. Waypoints sit at cell centres, and
/// a scan line (snapped to a row of centres, or oblique) passes up to half a diagonal from the centres of
/// the cells it crosses, so a cell centre omega / 2 from the line can be that much farther from the pass.
double coverage_tolerance(double du, double dv);

/// The start-direction test of Section V for one direction: scan lines `spacing` apart, each cut into
/// runs where it crosses the domain boundary.
struct DirectionCheck {
  double direction = 0.0;  ///< rad from +u, in [0, pi)
  int lines = 0;           ///< scan lines across the domain
  int passes = 0;          ///< runs over all lines (= lines when every line crosses the boundary twice)
  int breaks = 0;          ///< extra runs summed over lines: a line crossing the boundary 2n times adds n - 1
  bool valid() const { return breaks == 0; }
};

struct PatternResult {
  bool ok = false;
  std::string reason;              ///< why the pattern is unusable; empty when ok
  std::string note;                ///< what differs from the request (start direction rotated, domain split, detours)
  std::vector<Waypoint> waypoints; ///< consecutive waypoints are 4-neighbour cells linked in G
  double direction = 0.0;          ///< rad, raster start direction used
  int passes = 0;
  int breaks = 0;                  ///< raster: DirectionCheck::breaks of the direction used; spiral: times it left the domain by more than omega/2 and came back
  int pieces = 1;                  ///< raster: monotone pieces the domain was split into (1 = one raster)
  int detours = 0;                 ///< steps that had to leave the pattern's neighbourhood to stay in G
  int uncovered = 0;               ///< = uncovered_cells.size()
  std::vector<int> uncovered_cells;///< grid cells farther than coverage_radius from every on-pass segment
                                   ///< (consecutive waypoints of one pass, neither connecting, and the
                                   ///< passes' run-out of Waypoint::run_out), ascending
  int extended_ends = 0;           ///< pass ends whose run-out was lengthened beyond PatternOptions::run_out
                                   ///< to cover cells beside their line
  double coverage_radius = 0.0;    ///< m: omega / 2 + coverage_tolerance(du, dv)
  int excluded = 0;                ///< cells outside G's largest connected component, left out of the pattern
  std::vector<DirectionCheck> direction_checks;  ///< raster start directions tested, in order (up to the first valid one)
};

/// Checks one raster start direction (rad from +u) on the grid's cells, ignoring G. Throws
/// InvalidInputError for an empty grid or a spacing below min(du, dv).
DirectionCheck check_direction(const UvGrid& grid, double spacing, double direction);

/// Grid cells farther than `radius` (m, in uv) from every on-pass segment of `waypoints`: consecutive
/// waypoints of one pass, neither connecting (off-part overshoot included, at the uv it was given), ascending.
/// Cells outside the grid's largest 4-connected component are not checked.
std::vector<int> uncovered_cells(const UvGrid& grid, const std::vector<Waypoint>& waypoints, double radius);

/// G with every pair of 4-neighbouring cells linked (each pair once, lower index first).
std::vector<std::pair<int, int>> all_neighbour_edges(const UvGrid& grid);

/// Places the pattern on the grid. `edges` is G: pairs of cell indices with feasibility continuity;
/// consecutive waypoints are always linked 4-neighbours (links between other cells are ignored).
class PatternPlanner {
 public:
  /// Throws InvalidInputError for bad options (spacing not finite or below min(du, dv), step not in (0, pi]).
  PatternPlanner(const UvGrid& grid, std::vector<std::pair<int, int>> edges, const PatternOptions& options);
  /// Throws InvalidInputError for an empty grid or an edge naming a cell outside the grid.
  PatternResult plan() const;

 private:
  const UvGrid& grid_;
  std::vector<std::pair<int, int>> edges_;
  PatternOptions options_;
};

}  // namespace freecover
