#include "pattern/patterns.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace freecover::pattern_detail {

namespace {

constexpr double kEps = 1e-9;

// Cells grouped by their nearest scan line (a counting sort): cells of line i are
// order[start[i] .. start[i + 1]).
struct LineBuckets {
  std::vector<int> start;
  std::vector<int> order;
};

LineBuckets bucket_by_line(const std::vector<int>& cells, const std::vector<double>& offset, double first_offset,
                           double spacing, int lines) {
  auto line_of = [&](int cell) {
    return std::clamp(static_cast<int>(std::lround((offset[cell] - first_offset) / spacing)), 0, lines - 1);
  };
  LineBuckets b;
  b.start.assign(lines + 1, 0);
  for (int cell : cells) ++b.start[line_of(cell) + 1];
  for (int i = 0; i < lines; ++i) b.start[i + 1] += b.start[i];
  b.order.resize(cells.size());
  std::vector<int> next(b.start.begin(), b.start.end() - 1);
  for (int cell : cells) b.order[next[line_of(cell)]++] = cell;
  return b;
}

// Runs of one scan line: components of the cells within spacing / 2 + one cell of the line, keeping
// those that reach within spacing / 2 (a thin wedge at a boundary then joins its neighbours).
std::vector<Run> line_runs(const CellDomain& domain, const LineBuckets& buckets, const std::vector<double>& offset,
                           const std::vector<double>& along, double line_offset, double half_band, int line,
                           int bucket_reach, std::vector<int>& member, std::vector<int>& seen) {
  const double outer = half_band + domain.cell_extent() + kEps;
  const int lines = static_cast<int>(buckets.start.size()) - 1;
  const int first = buckets.start[std::max(0, line - bucket_reach)];
  const int last = buckets.start[std::min(lines, line + bucket_reach + 1)];
  for (int i = first; i < last; ++i) {
    const int cell = buckets.order[i];
    if (std::abs(offset[cell] - line_offset) <= outer) member[cell] = line;
  }

  std::vector<Run> runs;
  std::vector<int> queue;
  for (int i = first; i < last; ++i) {
    const int seed = buckets.order[i];
    if (seen[seed] == line || std::abs(offset[seed] - line_offset) > half_band + kEps) continue;
    Run run{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    queue.assign(1, seed);
    seen[seed] = line;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const int cell = queue[head];
      if (std::abs(offset[cell] - line_offset) <= half_band + kEps) {
        run.t_min = std::min(run.t_min, along[cell]);
        run.t_max = std::max(run.t_max, along[cell]);
      }
      for (int next : domain.grid_neighbours(cell))
        if (next >= 0 && member[next] == line && seen[next] != line) {
          seen[next] = line;
          queue.push_back(next);
        }
    }
    runs.push_back(run);
  }
  std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.t_min < b.t_min; });
  return runs;
}

bool overlap(const Run& a, const Run& b, double tolerance) {
  return a.t_min <= b.t_max + tolerance && b.t_min <= a.t_max + tolerance;
}

// Consecutive lines continue the same pieces when their runs overlap one to one, in order.
bool one_to_one(const std::vector<Run>& previous, const std::vector<Run>& current, double tolerance) {
  if (previous.size() != current.size()) return false;
  for (std::size_t i = 0; i < previous.size(); ++i)
    for (std::size_t j = 0; j < current.size(); ++j)
      if (overlap(previous[i], current[j], tolerance) != (i == j)) return false;
  return true;
}

// A monotone piece: consecutive scan lines from first_line, one run each.
struct Piece {
  int first_line = 0;
  std::vector<Run> runs;
};

std::vector<Piece> decompose(const LineScan& scan, double tolerance) {
  std::vector<Piece> pieces;
  std::vector<int> open;  // piece of each run of the previous line
  const std::vector<Run>* previous = nullptr;
  for (int line = 0; line < static_cast<int>(scan.runs.size()); ++line) {
    const std::vector<Run>& current = scan.runs[line];
    if (previous && !open.empty() && one_to_one(*previous, current, tolerance)) {
      for (std::size_t i = 0; i < current.size(); ++i) pieces[open[i]].runs.push_back(current[i]);
    } else {
      open.clear();
      for (const Run& run : current) {
        open.push_back(static_cast<int>(pieces.size()));
        pieces.push_back({line, {run}});
      }
    }
    previous = &current;
  }
  return pieces;
}

// One way through a piece: lines in increasing or decreasing order, the first pass toward +t or -t.
struct Traversal {
  bool lines_reversed = false;
  bool first_backward = false;
};

std::vector<Eigen::Vector2d> pass_polyline(const LineScan& scan, const Piece& piece, int i, bool backward) {
  const Run& run = piece.runs[i];
  const int line = piece.first_line + i;
  Eigen::Vector2d a = scan.point(line, run.t_min), b = scan.point(line, run.t_max);
  if (backward) std::swap(a, b);
  return {a, b};
}

Eigen::Vector2d traversal_start(const LineScan& scan, const Piece& piece, const Traversal& how) {
  const int i = how.lines_reversed ? static_cast<int>(piece.runs.size()) - 1 : 0;
  return pass_polyline(scan, piece, i, how.first_backward).front();
}

void raster_piece(const LineScan& scan, const Piece& piece, const Traversal& how, PathBuilder& path, int& pass) {
  const int n = static_cast<int>(piece.runs.size());
  for (int step = 0; step < n; ++step) {
    const int i = how.lines_reversed ? n - 1 - step : step;
    const bool backward = how.first_backward != (step % 2 == 1);
    const std::vector<Eigen::Vector2d> line = pass_polyline(scan, piece, i, backward);
    if (path.follow_line(line.front(), line.back(), pass)) ++pass;  // a run the line itself misses: no pass
  }
}

// How many lines cover offsets [s_min, s_max], centred so that every cell is within spacing / 2 of one.
int lines_for(double s_min, double s_max, double spacing) {
  return std::max(1, static_cast<int>(std::ceil((s_max - s_min) / spacing - kEps)));
}

// Row pitch across the scan lines when they run along a grid axis (0 otherwise).
double row_pitch(const CellDomain& domain, double direction) {
  if (std::abs(std::sin(direction)) < kEps) return domain.dv();
  if (std::abs(std::cos(direction)) < kEps) return domain.du();
  return 0.0;
}

// Sets scan.first_offset and returns the line count. Lines `spacing` apart, the first and last within
// spacing / 2 of the outermost cell centres (offsets s_min, s_max). Along a grid axis the lines sit on rows
// of cell centres, so that a pass's cells lie on its line: the spacing is rounded down to whole rows and the
// outermost lines stand at most spacing / 2 (rounded down to whole rows) inside the outermost rows.
int place_lines(const CellDomain& domain, double direction, double s_min, double s_max, LineScan& scan) {
  const double pitch = row_pitch(domain, direction);
  if (pitch == 0.0) {
    const int lines = lines_for(s_min, s_max, scan.spacing);
    scan.first_offset = 0.5 * (s_min + s_max) - 0.5 * (lines - 1) * scan.spacing;
    return lines;
  }
  const int rows = static_cast<int>(std::lround((s_max - s_min) / pitch));  // last row index; the first is 0
  const int gap = std::max(1, static_cast<int>(std::floor(scan.spacing / pitch + kEps)));
  const int margin = static_cast<int>(std::floor(0.5 * scan.spacing / pitch + kEps));
  const int lines = 1 + std::max(0, static_cast<int>(std::ceil(static_cast<double>(rows - 2 * margin) / gap - kEps)));
  const int span = (lines - 1) * gap;  // <= rows, since gap <= 2 * margin + 1
  const int first = std::clamp(static_cast<int>(std::lround(0.5 * (rows - span))), std::max(0, rows - margin - span),
                               std::min(margin, std::max(0, rows - span)));
  scan.spacing = gap * pitch;
  scan.first_offset = s_min + first * pitch;
  return lines;
}

}  // namespace

int count_lines(const CellDomain& domain, double spacing, double direction) {
  const Eigen::Vector2d across(-std::sin(direction), std::cos(direction));
  double s_min = std::numeric_limits<double>::infinity(), s_max = -s_min;
  for (int i = 0; i < domain.size(); ++i)
    if (domain.active(i)) {
      s_min = std::min(s_min, across.dot(domain.uv(i)));
      s_max = std::max(s_max, across.dot(domain.uv(i)));
    }
  if (s_min > s_max) return 0;
  LineScan scan;
  scan.spacing = spacing;
  return place_lines(domain, direction, s_min, s_max, scan);
}

LineScan scan_direction(const CellDomain& domain, double spacing, double direction) {
  LineScan scan;
  scan.spacing = spacing;
  scan.along = Eigen::Vector2d(std::cos(direction), std::sin(direction));
  scan.across = Eigen::Vector2d(-scan.along.y(), scan.along.x());
  scan.check.direction = direction;

  const int n = domain.size();
  std::vector<double> offset(n), along(n);
  std::vector<int> cells;
  double s_min = std::numeric_limits<double>::infinity(), s_max = -s_min;
  for (int i = 0; i < n; ++i) {
    if (!domain.active(i)) continue;
    offset[i] = scan.across.dot(domain.uv(i));
    along[i] = scan.along.dot(domain.uv(i));
    s_min = std::min(s_min, offset[i]);
    s_max = std::max(s_max, offset[i]);
    cells.push_back(i);
  }
  if (cells.empty()) return scan;
  const int lines = place_lines(domain, direction, s_min, s_max, scan);

  const LineBuckets buckets = bucket_by_line(cells, offset, scan.first_offset, scan.spacing, lines);
  const int bucket_reach = static_cast<int>(std::ceil((0.5 * spacing + domain.cell_extent()) / scan.spacing));
  std::vector<int> member(n, -1), seen(n, -1);
  scan.runs.resize(lines);
  for (int line = 0; line < lines; ++line) {
    scan.runs[line] = line_runs(domain, buckets, offset, along, scan.point(line, 0.0).dot(scan.across), 0.5 * spacing,
                                line, bucket_reach, member, seen);
    const int runs = static_cast<int>(scan.runs[line].size());
    scan.check.passes += runs;
    scan.check.breaks += std::max(0, runs - 1);
  }
  scan.check.lines = lines;
  return scan;
}

RasterSteps raster_steps(const CellDomain& domain, const LineScan& scan) {
  const std::vector<Piece> pieces = decompose(scan, domain.cell_extent());
  PathBuilder path(domain, 0.5 * scan.spacing);
  RasterSteps out;
  out.pieces = static_cast<int>(pieces.size());
  std::vector<char> done(pieces.size(), 0);
  int pass = 0;
  for (std::size_t round = 0; round < pieces.size(); ++round) {
    // The first piece starts at its first line's -t end; later ones wherever is nearest the path's end.
    std::size_t best_piece = 0;
    Traversal best_how;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      if (done[p]) continue;
      if (path.empty()) {
        best_piece = p;
        break;
      }
      for (const Traversal how : {Traversal{false, false}, Traversal{false, true}, Traversal{true, false},
                                  Traversal{true, true}}) {
        const double d = (traversal_start(scan, pieces[p], how) - domain.uv(path.last_cell())).norm();
        if (d < best_distance - kEps) {
          best_distance = d;
          best_piece = p;
          best_how = how;
        }
      }
    }
    done[best_piece] = 1;
    raster_piece(scan, pieces[best_piece], best_how, path, pass);
  }
  out.steps = path.steps();
  out.passes = pass;
  out.detours = path.detours() + path.breaks();  // a pass of a piece never leaves the domain far: both are detours
  return out;
}

}  // namespace freecover::pattern_detail
