#pragma once
// The pattern area's view of the uv grid: cells on a dense (j, k) table, the 4-neighbour links of
// the connectivity graph G, and a path builder that turns uv polylines into linked cell sequences.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace freecover::pattern_detail {

/// Cells of a uv grid on a dense table, restricted to the largest 4-connected component of G.
class CellDomain {
 public:
  /// `jk` holds each cell's grid position; cell i's centre is uv_min + ((j + 0.5) du, (k + 0.5) dv).
  /// `edges` are G's links between cell indices; links between cells that are not 4-neighbours are ignored.
  /// Throws InvalidInputError for an edge index outside [0, jk.size()).
  CellDomain(const std::vector<Eigen::Vector2i>& jk, double du, double dv, const Eigen::Vector2d& uv_min,
             const std::vector<std::pair<int, int>>& edges);

  int size() const { return static_cast<int>(uv_.size()); }
  double du() const { return du_; }
  double dv() const { return dv_; }
  double cell_extent() const { return std::max(du_, dv_); }  ///< m, the larger cell side
  const Eigen::Vector2d& uv(int cell) const { return uv_[cell]; }  ///< centre, m
  const Eigen::Vector2i& grid_position(int cell) const { return jk_[cell]; }  ///< (j, k)
  /// In the pattern domain: the largest component of G (all cells if G links them all).
  bool active(int cell) const { return active_[cell] != 0; }
  int num_active() const { return num_active_; }
  /// Active cell at grid position (j, k), or -1.
  int at(int j, int k) const;
  /// Grid position (j, k) containing uv, possibly off the table.
  Eigen::Vector2i position_of(const Eigen::Vector2d& uv) const { return position(uv); }
  /// Active cell containing uv, or -1. Ties on a cell border go to the upper cell.
  int cell_at(const Eigen::Vector2d& uv) const;
  /// Active cell whose centre is nearest to uv among those within `radius`, or -1.
  int nearest_within(const Eigen::Vector2d& uv, double radius) const;
  /// Active 4-neighbours of `cell` by grid position (ignores G).
  std::array<int, 4> grid_neighbours(int cell) const;
  /// Active 4-neighbours linked to `cell` in G (-1 for none).
  const std::array<int, 4>& links(int cell) const { return links_[cell]; }
  bool linked(int a, int b) const;

 private:
  Eigen::Vector2i position(const Eigen::Vector2d& uv) const;  // (j, k) containing uv, maybe off the table
  void keep_largest_component();

  double du_, dv_;
  Eigen::Vector2d uv_min_;
  int nj_ = 0, nk_ = 0;
  std::vector<Eigen::Vector2i> jk_;
  std::vector<Eigen::Vector2d> uv_;
  std::vector<int> table_;  // nj_ * nk_, cell index or -1 (before the component filter)
  std::vector<std::array<int, 4>> links_;
  std::vector<char> active_;
  int num_active_ = 0;
};

/// One step of a pattern on the grid.
struct Step {
  int cell = -1;
  int pass = 0;
  bool connecting = false;  ///< part of a move between passes (or pieces), not of a pass itself
};

/// Turns uv polylines into one sequence of cells in which consecutive cells are linked 4-neighbours.
/// Polyline samples off the domain but within `reach` of it are projected onto the nearest cell; samples
/// farther off are dropped, and where the polyline comes back after passing farther than reach + one cell
/// from the domain (the boundary's staircase aside) the path has a break.
class PathBuilder {
 public:
  PathBuilder(const CellDomain& domain, double reach);

  /// Follows `polyline` (uv, m) as pass `pass`. With `connect`, a non-empty path is first joined to the
  /// polyline's start by a straight connecting move (steps marked connecting); without, the path simply
  /// continues (the next turn of a spiral). A gap between consecutive cells is bridged through G near the
  /// polyline, or else anywhere in G (a detour).
  void follow(const std::vector<Eigen::Vector2d>& polyline, int pass, bool connect);
  /// A raster pass along the straight scan line `from` -> `to` (uv, m): the cells the line itself crosses,
  /// trimmed at both ends to where it enters and leaves the domain, never projected sideways onto a
  /// neighbouring row (no stair steps along a ragged boundary). A non-empty path is first joined to the
  /// pass's first cell by a connecting move along the shortest path in G. Where the line leaves the domain inside the pass, or crosses two
  /// cells G does not link, the gap is bridged through G by a connecting move (counted as a detour).
  /// Returns false, adding nothing, when the line crosses no cell.
  bool follow_line(const Eigen::Vector2d& from, const Eigen::Vector2d& to, int pass);

  const std::vector<Step>& steps() const { return steps_; }
  bool empty() const { return steps_.empty(); }
  int last_cell() const { return steps_.back().cell; }
  int breaks() const { return breaks_; }
  int detours() const { return detours_; }

 private:
  int resolve(const Eigen::Vector2d& uv) const;  // the cell a sample stands for, -1 if clipped
  void append_samples(const std::vector<Eigen::Vector2d>& samples, int pass, bool connecting);
  void step_to(int cell, int pass, bool connecting);
  // Shortest path in G from a to b (exclusive of a, inclusive of b); `near` limits it to cells close to
  // that polyline. Among the shortest, it keeps its direction as long as it can (fewest turns, greedily).
  // Empty when there is none (or a == b).
  std::vector<int> shortest_path(int a, int b, const std::vector<Eigen::Vector2d>* near);
  void push(int cell, int pass, bool connecting);

  const CellDomain& domain_;
  double reach_;
  double sample_step_;
  std::vector<Step> steps_;
  int breaks_ = 0;
  int detours_ = 0;
  std::vector<Eigen::Vector2d> stretch_;  // samples since the last cell was pushed
  bool clipped_ = false;                  // a sample of stretch_ lay farther than reach + one cell off the domain
  std::vector<int> visit_stamp_;  // BFS bookkeeping, sized once
  std::vector<int> distance_;  // BFS steps to the target
  std::vector<int> queue_;
  int stamp_ = 0;
};

/// Points every `step` metres along the polyline, its vertices included.
std::vector<Eigen::Vector2d> resample(const std::vector<Eigen::Vector2d>& polyline, double step);

/// Distance from p to the polyline (a single point counts as a polyline).
double distance_to_polyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& polyline);

/// A straight stretch sprayed on, uv, m (a point when both ends agree).
using Segment = std::pair<Eigen::Vector2d, Eigen::Vector2d>;

/// Where the spray stops at one end of a pass and its run-out (or, at a pass's start, lead-in) beyond.
struct PassEnd {
  std::size_t step = 0;                                   ///< index of the pass's end step in the sequence
  std::size_t inner = 0;                                  ///< the step `direction` is taken from (up to two back)
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();   ///< unit, uv, outward along the pass's end direction
  double length = 0.0;                                    ///< m the run-out reaches past the end cell's centre
  double sprayed = 0.0;                                   ///< m of it (from the end) sprayed: coverage counts these
  /// +1: `direction` leads away from `inner`; -1: toward it (a doubled lone step with a piece of its pass on
  /// one side only: its other end runs on along the same line, through the cell).
  int sign = 1;
};

/// Each lone on-pass step (one between connecting steps, as a detour leaves a piece of a pass) that has
/// another on-pass step of its pass before or after it is doubled: the run then has two ends, which run out
/// along the pass's own line (pass_ends) as add_overshoot extends them, so the piece is sprayed across its
/// cell like any other instead of not at all. Returns how many steps were doubled.
int double_lone_steps(std::vector<Step>& steps);

/// The ends of the runs of two or more on-pass steps (two consecutive steps of one pass, neither
/// connecting) where the spray stops: the sequence's ends and next to a connecting step, as add_overshoot
/// extends them. Direction over up to the run's last three cells; for a doubled lone step
/// (double_lone_steps), away from the nearest on-pass step of its pass on the other side, or, with none on
/// that side, toward the nearest on the near side (both ends on the one line through the cell). Length
/// `run_out` m.
std::vector<PassEnd> pass_ends(const CellDomain& domain, const std::vector<Step>& steps, double run_out);

/// Lengthens ends along their own line so that every cell that some end could cover does: for each cell
/// farther than `radius` from the segments, the end needing the shortest run-out to come within `radius`
/// of it gets that run-out, if it is at most `max_length` m, and `margin` m more (up to `max_length`).
void extend_ends_to_cover(const CellDomain& domain, const std::vector<Step>& steps, double radius,
                          double max_length, std::vector<PassEnd>& ends, double margin = 0.0);

/// A doubled lone step's ends (double_lone_steps) spray only across its own cell (half the cell's extent along
/// the line each way) and as far on as a cell beside it that no other stretch covers needs (`radius` less
/// `margin`, then `margin` more, up to the end's length); the rest of the run-out is spray-off motion.
/// Every cell the ends covered before is still within `radius` of a sprayed stretch. du, dv: m, the cell size.
void trim_lone_sprays(const CellDomain& domain, const std::vector<Step>& steps, double radius, double du, double dv,
                      std::vector<PassEnd>& ends, double margin = 0.0);

/// The on-pass segments of `steps` (a lone on-pass step is a point) and the sprayed run-out of each end.
std::vector<Segment> pass_segments(const CellDomain& domain, const std::vector<Step>& steps,
                                   const std::vector<PassEnd>& ends);
/// The same with every end's run-out `run_out` m (pass_ends).
std::vector<Segment> pass_segments(const CellDomain& domain, const std::vector<Step>& steps, double run_out);

/// Active cells farther than `radius` from every segment, ascending.
std::vector<int> uncovered_cells(const CellDomain& domain, const std::vector<Segment>& segments, double radius);

}  // namespace freecover::pattern_detail
