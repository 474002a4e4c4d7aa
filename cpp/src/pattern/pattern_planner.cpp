#include <freecover/pattern/pattern_planner.hpp>

#include "pattern/patterns.hpp"
#include "geometry/angle.hpp"
#include "text.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

namespace freecover {

namespace {

using pattern_detail::CellDomain;
using pattern_detail::LineScan;
using pattern_detail::Step;

using detail::format_deg;
using detail::kPi;
// A pass end runs out at most this many spacings farther than the overshoot to cover the cells beside it:
// enough for a boundary down to about 1 in 2 against the scan lines, whose rows jut out about
// spacing / slope between two lines; a longer jut (a spur) stays uncovered and is reported.
constexpr double kMaxExtraRunOut = 2.0;
// m a lengthened end reaches inside the coverage radius: Stage D extends it from the waypoint as aimed,
// whose uv carries the mesh's rounding (1e-8 m on a mesh in mm), and judges coverage again.
constexpr double kRunOutMargin = 1e-6;
// Cells (of max(du, dv)) a lengthened end runs on past what the radius needs: the timed spot turns before
// a run-out's tip, where the corner blend rounds the turn back over up to half the shorter interval
// there (a run-out step, about a cell: 5 mm short of a 16 mm step's tip on a plate), and the plan is
// judged on the timed spot.
constexpr double kTipMargin = 0.5;


// Lines are undirected: a start direction lives in [0, pi).
double wrap_direction(double rad) {
  const double wrapped = std::fmod(rad, kPi);
  return wrapped < 0 ? wrapped + kPi : wrapped;
}

// Angle between two line directions, in [0, pi / 2].
double direction_distance(double a, double b) {
  const double d = std::abs(wrap_direction(a) - wrap_direction(b));
  return std::min(d, kPi - d);
}

void check_spacing(const UvGrid& grid, double spacing) {
  if (!std::isfinite(spacing) || spacing < std::min(grid.du(), grid.dv()))
    throw InvalidInputError("pattern spacing must be finite and at least the cell size min(du, dv) = " +
                            std::to_string(std::min(grid.du(), grid.dv())) + " m, got " + std::to_string(spacing));
}

CellDomain make_domain(const UvGrid& grid, const std::vector<std::pair<int, int>>& edges) {
  if (grid.size() == 0) throw InvalidInputError("uv grid has no cells to place a pattern on");
  std::vector<Eigen::Vector2i> jk;
  jk.reserve(grid.size());
  for (const UvCell& c : grid.cells()) jk.emplace_back(c.j, c.k);
  return CellDomain(jk, grid.du(), grid.dv(), grid.uv_min(), edges);
}

// The directions to test, in order. A requested direction first, then rotated step by step (the paper's
// rotate-and-retest). Auto: every step over [0, pi), fewest scan lines first (a valid direction has one pass
// per line), ties nearest +u; so the first valid one is the valid one with the fewest passes.
std::vector<double> candidate_directions(const CellDomain& domain, const PatternOptions& options) {
  const double start = options.direction ? wrap_direction(*options.direction) : 0.0;
  const int count = std::max(1, static_cast<int>(std::ceil(kPi / options.direction_step - 1e-9)));
  std::vector<double> out;
  for (int i = 0; i < count; ++i) out.push_back(wrap_direction(start + i * options.direction_step));
  if (options.direction) return out;
  std::vector<std::pair<int, double>> keyed;
  for (double d : out) keyed.emplace_back(pattern_detail::count_lines(domain, options.spacing, d), d);
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.first, direction_distance(a.second, 0.0)) <
           std::make_pair(b.first, direction_distance(b.second, 0.0));
  });
  for (std::size_t i = 0; i < keyed.size(); ++i) out[i] = keyed[i].second;
  return out;
}

// The first valid direction tested (testing stops there); with none valid, the fewest breaks, then the
// fewest passes, then the one nearest the start direction.
const LineScan& choose_direction(const std::vector<LineScan>& scans, const PatternOptions& options) {
  if (scans.back().check.valid()) return scans.back();
  const double start = options.direction ? wrap_direction(*options.direction) : 0.0;
  auto key = [&](const LineScan& s) {
    return std::make_tuple(s.check.breaks, s.check.passes, direction_distance(s.check.direction, start));
  };
  return *std::min_element(scans.begin(), scans.end(),
                           [&](const LineScan& a, const LineScan& b) { return key(a) < key(b); });
}

void plan_raster(const CellDomain& domain, const PatternOptions& options, PatternResult& result,
                 std::vector<Step>& steps) {
  std::vector<LineScan> scans;
  for (double direction : candidate_directions(domain, options)) {
    scans.push_back(pattern_detail::scan_direction(domain, options.spacing, direction));
    result.direction_checks.push_back(scans.back().check);
    if (scans.back().check.valid()) break;
  }
  const LineScan& scan = choose_direction(scans, options);
  pattern_detail::RasterSteps raster = pattern_detail::raster_steps(domain, scan);
  steps = std::move(raster.steps);
  result.direction = scan.check.direction;
  result.passes = raster.passes;
  result.breaks = scan.check.breaks;
  result.pieces = raster.pieces;
  result.detours = raster.detours;
  result.ok = true;

  std::ostringstream note;
  if (options.direction && !result.direction_checks.front().valid() && scan.check.valid())
    note << "start direction " << format_deg(*options.direction, 1) << " has scan lines crossing the domain boundary "
         << "more than twice (" << result.direction_checks.front().breaks << " breaks); rotated to "
         << format_deg(result.direction, 1) << ". ";
  if (std::abs(scan.spacing - options.spacing) > 1e-12)
    note << "scan lines " << scan.spacing << " m apart: the spacing " << options.spacing
         << " m rounded down to whole rows of cells, so that each pass runs along cell centres. ";
  if (!scan.check.valid())
    note << "no start direction gives scan lines that cross the domain boundary only twice (best "
         << format_deg(result.direction, 1) << " with " << scan.check.breaks << " breaks); the domain was split into "
         << raster.pieces << " monotone pieces, each rastered at that direction and linked in order. ";
  result.note = note.str();
}

void plan_spiral(const CellDomain& domain, const PatternOptions& options, PatternResult& result,
                 std::vector<Step>& steps) {
  const bool dual = options.kind == PatternKind::DualSpiral;
  pattern_detail::SpiralSteps spiral = pattern_detail::spiral_steps(domain, options.spacing, dual);
  steps = std::move(spiral.steps);
  result.passes = spiral.passes;
  result.breaks = spiral.breaks;
  result.detours = spiral.detours;
  result.ok = spiral.breaks == 0;
  if (!result.ok) {
    std::ostringstream reason;
    reason << "the " << (dual ? "dual spiral" : "spiral") << " about uv (" << spiral.centre.x() << ", "
           << spiral.centre.y() << ") m does not fit this domain: it leaves the domain by more than omega/2 and "
           << "comes back " << spiral.breaks << " times, so it cannot be followed without breaks; use a raster";
    result.reason = reason.str();
  }
}

Waypoint to_waypoint(const UvGrid& grid, const Step& step) {
  const UvCell& cell = grid.cell(step.cell);
  Waypoint w;
  w.cell = step.cell;
  w.pass = step.pass;
  w.uv = cell.uv;
  w.point = cell.point;
  w.normal = cell.normal;
  w.face = cell.face;
  w.connecting = step.connecting;
  return w;
}

}  // namespace

double coverage_tolerance(double du, double dv) { return 0.5 * std::hypot(du, dv); }

PatternKind pattern_kind_from_string(const std::string& name) {
  if (name == "raster") return PatternKind::Raster;
  if (name == "spiral") return PatternKind::Spiral;
  if (name == "dual_spiral") return PatternKind::DualSpiral;
  throw InvalidInputError("unknown pattern kind '" + name + "' (expected raster, spiral or dual_spiral)");
}

const char* to_string(PatternKind kind) {
  switch (kind) {
    case PatternKind::Raster: return "raster";
    case PatternKind::Spiral: return "spiral";
    case PatternKind::DualSpiral: return "dual_spiral";
  }
  return "unknown";
}

DirectionCheck check_direction(const UvGrid& grid, double spacing, double direction) {
  check_spacing(grid, spacing);
  if (!std::isfinite(direction)) throw InvalidInputError("raster start direction must be finite");
  const CellDomain domain = make_domain(grid, all_neighbour_edges(grid));
  return pattern_detail::scan_direction(domain, spacing, wrap_direction(direction)).check;
}

std::vector<int> uncovered_cells(const UvGrid& grid, const std::vector<Waypoint>& waypoints, double radius) {
  const CellDomain domain = make_domain(grid, all_neighbour_edges(grid));
  std::vector<pattern_detail::Segment> segments;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (w.connecting) continue;
    const bool joined = i + 1 < waypoints.size() && !waypoints[i + 1].connecting && waypoints[i + 1].pass == w.pass;
    segments.emplace_back(w.uv, joined ? waypoints[i + 1].uv : w.uv);
  }
  return pattern_detail::uncovered_cells(domain, segments, radius);
}

std::vector<std::pair<int, int>> all_neighbour_edges(const UvGrid& grid) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < grid.size(); ++i)
    for (int n : grid.neighbours(i))
      if (n > i) edges.emplace_back(i, n);
  return edges;
}

PatternPlanner::PatternPlanner(const UvGrid& grid, std::vector<std::pair<int, int>> edges,
                               const PatternOptions& options)
    : grid_(grid), edges_(std::move(edges)), options_(options) {
  check_spacing(grid_, options_.spacing);
  if (!std::isfinite(options_.run_out) || options_.run_out < 0)
    throw InvalidInputError("pattern run_out must be >= 0 m, got " + std::to_string(options_.run_out));
  if (!std::isfinite(options_.direction_step) || options_.direction_step <= 0 || options_.direction_step > kPi)
    throw InvalidInputError("pattern direction_step must be in (0, pi] rad, got " +
                            std::to_string(options_.direction_step));
  if (options_.direction && !std::isfinite(*options_.direction))
    throw InvalidInputError("raster start direction must be finite (or unset for auto)");
}

PatternResult PatternPlanner::plan() const {
  const CellDomain domain = make_domain(grid_, edges_);
  PatternResult result;
  std::vector<Step> steps;
  if (options_.kind == PatternKind::Raster)
    plan_raster(domain, options_, result, steps);
  else
    plan_spiral(domain, options_, result, steps);

  pattern_detail::double_lone_steps(steps);
  result.waypoints.reserve(steps.size());
  for (const Step& s : steps) result.waypoints.push_back(to_waypoint(grid_, s));
  result.coverage_radius = 0.5 * options_.spacing + coverage_tolerance(grid_.du(), grid_.dv());
  std::vector<pattern_detail::PassEnd> ends = pattern_detail::pass_ends(domain, steps, options_.run_out);
  pattern_detail::extend_ends_to_cover(domain, steps, result.coverage_radius - kRunOutMargin,
                                       options_.run_out + kMaxExtraRunOut * options_.spacing, ends,
                                       kTipMargin * std::max(grid_.du(), grid_.dv()));
  pattern_detail::trim_lone_sprays(domain, steps, result.coverage_radius, grid_.du(), grid_.dv(), ends,
                                   kTipMargin * std::max(grid_.du(), grid_.dv()));
  for (const pattern_detail::PassEnd& end : ends) {
    Waypoint& w = result.waypoints[end.step];
    w.run_out = end.length;
    // An end that sprays all of its run-out sprays however far Stage D runs it out (the overshoot in m, which
    // may reach a hair past run_out's length in uv): a finite spray_out there turned the spray off a hair
    // before the tip, a step of no length in the timed path.
    if (end.sprayed < end.length) w.spray_out = end.sprayed;
    w.line_chord = end.sign * (w.point - result.waypoints[end.inner].point);
    w.line_chord_uv = end.sign * (w.uv - result.waypoints[end.inner].uv);
    if (end.length > options_.run_out) ++result.extended_ends;
  }
  result.uncovered_cells = pattern_detail::uncovered_cells(domain, pattern_detail::pass_segments(domain, steps, ends),
                                                           result.coverage_radius);
  result.uncovered = static_cast<int>(result.uncovered_cells.size());
  if (result.extended_ends > 0)
    result.note += std::to_string(result.extended_ends) +
                   " pass ends run out farther than the overshoot, along their own line, to cover the cells beside "
                   "them at a ragged boundary. ";
  result.excluded = domain.size() - domain.num_active();
  if (result.detours > 0)
    result.note += std::to_string(result.detours) +
                   " steps were routed through G away from the pattern where its direct cells are not linked. ";
  if (result.excluded > 0 && result.ok) {
    result.ok = false;
    result.reason = std::to_string(result.excluded) +
                    " cells are not connected to the rest of the grid in G and are left out of the pattern";
  }
  return result;
}

}  // namespace freecover
