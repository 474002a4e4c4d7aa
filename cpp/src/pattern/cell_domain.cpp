#include "pattern/cell_domain.hpp"

#include <freecover/error.hpp>

#include <cmath>
#include <string>

namespace freecover::pattern_detail {

namespace {

// Grid coordinates are offset by this fraction of a cell before flooring, so that a point on a cell
// border (a scan line exactly between two rows) lands in the same cell whatever the rounding noise.
constexpr double kBorderBias = 1e-6;

int direction_slot(const Eigen::Vector2i& from, const Eigen::Vector2i& to) {
  const Eigen::Vector2i d = to - from;
  if (d == Eigen::Vector2i(1, 0)) return 0;
  if (d == Eigen::Vector2i(-1, 0)) return 1;
  if (d == Eigen::Vector2i(0, 1)) return 2;
  if (d == Eigen::Vector2i(0, -1)) return 3;
  return -1;
}

}  // namespace

CellDomain::CellDomain(const std::vector<Eigen::Vector2i>& jk, double du, double dv, const Eigen::Vector2d& uv_min,
                       const std::vector<std::pair<int, int>>& edges)
    : du_(du), dv_(dv), uv_min_(uv_min), jk_(jk) {
  if (!(du > 0) || !(dv > 0) || !std::isfinite(du) || !std::isfinite(dv))
    throw InvalidInputError("uv grid cell size must be positive and finite");
  for (const Eigen::Vector2i& p : jk_) {
    if (p.x() < 0 || p.y() < 0) throw InvalidInputError("uv grid cell with a negative (j, k) position");
    nj_ = std::max(nj_, p.x() + 1);
    nk_ = std::max(nk_, p.y() + 1);
  }
  table_.assign(static_cast<std::size_t>(nj_) * nk_, -1);
  uv_.reserve(jk_.size());
  for (int i = 0; i < static_cast<int>(jk_.size()); ++i) {
    int& slot = table_[static_cast<std::size_t>(jk_[i].y()) * nj_ + jk_[i].x()];
    if (slot >= 0)
      throw InvalidInputError("uv grid cells " + std::to_string(slot) + " and " + std::to_string(i) +
                              " share the grid position (" + std::to_string(jk_[i].x()) + ", " +
                              std::to_string(jk_[i].y()) + ")");
    slot = i;
    uv_.push_back(uv_min_ + Eigen::Vector2d((jk_[i].x() + 0.5) * du_, (jk_[i].y() + 0.5) * dv_));
  }

  links_.assign(jk_.size(), {-1, -1, -1, -1});
  const int n = size();
  for (const auto& [a, b] : edges) {
    if (a < 0 || a >= n || b < 0 || b >= n)
      throw InvalidInputError("connectivity edge (" + std::to_string(a) + ", " + std::to_string(b) +
                              ") names a cell outside [0, " + std::to_string(n) + ")");
    const int slot = direction_slot(jk_[a], jk_[b]);
    if (slot < 0) continue;  // diagonal links of an 8-neighbour G: patterns step between 4-neighbours only
    links_[a][slot] = b;
    links_[b][slot ^ 1] = a;  // slots come in opposite pairs (0, 1) and (2, 3)
  }
  keep_largest_component();
}

void CellDomain::keep_largest_component() {
  const int n = size();
  std::vector<int> component(n, -1);
  std::vector<int> queue;
  int best = -1, best_size = 0;
  for (int seed = 0, id = 0; seed < n; ++seed) {
    if (component[seed] >= 0) continue;
    queue.assign(1, seed);
    component[seed] = id;
    for (std::size_t head = 0; head < queue.size(); ++head)
      for (int next : links_[queue[head]])
        if (next >= 0 && component[next] < 0) {
          component[next] = id;
          queue.push_back(next);
        }
    if (static_cast<int>(queue.size()) > best_size) {
      best_size = static_cast<int>(queue.size());
      best = id;
    }
    ++id;
  }
  active_.assign(n, 0);
  for (int i = 0; i < n; ++i) active_[i] = component[i] == best;
  num_active_ = best_size;
}

Eigen::Vector2i CellDomain::position(const Eigen::Vector2d& uv) const {
  return {static_cast<int>(std::floor((uv.x() - uv_min_.x()) / du_ + kBorderBias)),
          static_cast<int>(std::floor((uv.y() - uv_min_.y()) / dv_ + kBorderBias))};
}

int CellDomain::at(int j, int k) const {
  if (j < 0 || k < 0 || j >= nj_ || k >= nk_) return -1;
  const int cell = table_[static_cast<std::size_t>(k) * nj_ + j];
  return cell >= 0 && active_[cell] ? cell : -1;
}

int CellDomain::cell_at(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2i p = position(uv);
  return at(p.x(), p.y());
}

int CellDomain::nearest_within(const Eigen::Vector2d& uv, double radius) const {
  const Eigen::Vector2i lo = position(uv - Eigen::Vector2d(radius, radius));
  const Eigen::Vector2i hi = position(uv + Eigen::Vector2d(radius, radius));
  int best = -1;
  double best_d2 = radius * radius;
  for (int k = std::max(lo.y(), 0); k <= std::min(hi.y(), nk_ - 1); ++k)
    for (int j = std::max(lo.x(), 0); j <= std::min(hi.x(), nj_ - 1); ++j) {
      const int cell = at(j, k);
      if (cell < 0) continue;
      const double d2 = (uv_[cell] - uv).squaredNorm();
      if (d2 <= best_d2 && (best < 0 || d2 < best_d2)) {
        best = cell;
        best_d2 = d2;
      }
    }
  return best;
}

std::array<int, 4> CellDomain::grid_neighbours(int cell) const {
  const Eigen::Vector2i& p = jk_[cell];
  return {at(p.x() + 1, p.y()), at(p.x() - 1, p.y()), at(p.x(), p.y() + 1), at(p.x(), p.y() - 1)};
}

bool CellDomain::linked(int a, int b) const {
  for (int next : links_[a])
    if (next == b) return true;
  return false;
}

PathBuilder::PathBuilder(const CellDomain& domain, double reach)
    : domain_(domain),
      reach_(reach),
      sample_step_(std::min(domain.du(), domain.dv()) / 3.0),
      visit_stamp_(domain.size(), 0),
      parent_(domain.size(), -1) {}

void PathBuilder::follow(const std::vector<Eigen::Vector2d>& polyline, int pass, bool connect) {
  if (polyline.empty()) return;
  if (connect && !empty()) {
    std::vector<Eigen::Vector2d> move = resample({domain_.uv(last_cell()), polyline.front()}, sample_step_);
    move.pop_back();  // the polyline's first sample: its cell starts the pass
    append_samples(move, pass, true);
  }
  append_samples(resample(polyline, sample_step_), pass, false);
}

void PathBuilder::connect_to(int cell, int pass) {
  if (empty()) {
    push(cell, pass, true);
    return;
  }
  for (int next : shortest_path(last_cell(), cell, nullptr)) push(next, pass, true);
}

int PathBuilder::entry_cell(const std::vector<Eigen::Vector2d>& polyline) const {
  for (const Eigen::Vector2d& p : resample(polyline, sample_step_)) {
    const int cell = resolve(p);
    if (cell >= 0) return cell;
  }
  return -1;
}

int PathBuilder::resolve(const Eigen::Vector2d& uv) const {
  const int cell = domain_.cell_at(uv);
  return cell >= 0 ? cell : domain_.nearest_within(uv, reach_);
}

void PathBuilder::append_samples(const std::vector<Eigen::Vector2d>& samples, int pass, bool connecting) {
  for (const Eigen::Vector2d& p : samples) {
    const int cell = resolve(p);
    stretch_.push_back(p);
    if (cell < 0) {
      // Within one more cell of the domain the miss is the boundary's staircase, not a real departure.
      if (domain_.nearest_within(p, reach_ + domain_.cell_extent()) < 0) clipped_ = true;
      continue;
    }
    if (empty())
      push(cell, pass, connecting);
    else if (cell != last_cell())
      step_to(cell, pass, connecting);
    stretch_.assign(1, p);
    clipped_ = false;
  }
}

void PathBuilder::step_to(int cell, int pass, bool connecting) {
  if (!clipped_ && domain_.linked(last_cell(), cell)) {
    push(cell, pass, connecting);
    return;
  }
  std::vector<int> route;
  if (clipped_) {
    ++breaks_;  // the polyline left the domain by more than `reach` and came back
    route = shortest_path(last_cell(), cell, nullptr);
  } else {
    route = shortest_path(last_cell(), cell, &stretch_);
    if (route.empty()) {
      ++detours_;
      route = shortest_path(last_cell(), cell, nullptr);
    }
  }
  for (int next : route) push(next, pass, connecting);
}

std::vector<int> PathBuilder::shortest_path(int a, int b, const std::vector<Eigen::Vector2d>* near) {
  // A diagonal step or a projected sample needs a detour of about a cell; allow a little more than the
  // reach so that the route can follow the domain's boundary around a corner.
  const double near_radius = 2.0 * reach_ + domain_.cell_extent();
  ++stamp_;
  queue_.assign(1, a);
  visit_stamp_[a] = stamp_;
  parent_[a] = -1;
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const int x = queue_[head];
    for (int y : domain_.links(x)) {
      if (y < 0 || visit_stamp_[y] == stamp_) continue;
      if (near && distance_to_polyline(domain_.uv(y), *near) > near_radius) continue;
      visit_stamp_[y] = stamp_;
      parent_[y] = x;
      if (y == b) {
        std::vector<int> route;
        for (int c = b; c != a; c = parent_[c]) route.push_back(c);
        return {route.rbegin(), route.rend()};
      }
      queue_.push_back(y);
    }
  }
  return {};
}

void PathBuilder::push(int cell, int pass, bool connecting) { steps_.push_back({cell, pass, connecting}); }

std::vector<Eigen::Vector2d> resample(const std::vector<Eigen::Vector2d>& polyline, double step) {
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i + 1 < polyline.size(); ++i) {
    const Eigen::Vector2d& a = polyline[i];
    const Eigen::Vector2d& b = polyline[i + 1];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int s = 0; s < n; ++s) out.push_back(a + (b - a) * (static_cast<double>(s) / n));
  }
  if (!polyline.empty()) out.push_back(polyline.back());
  return out;
}

double distance_to_polyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& polyline) {
  double best = polyline.empty() ? INFINITY : (p - polyline.front()).norm();
  for (std::size_t i = 0; i + 1 < polyline.size(); ++i) {
    const Eigen::Vector2d ab = polyline[i + 1] - polyline[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - polyline[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (polyline[i] + t * ab)).norm());
  }
  return best;
}

int count_uncovered(const CellDomain& domain, const std::vector<Step>& steps, double radius) {
  std::vector<char> covered(domain.size(), 0);
  std::vector<char> seen(domain.size(), 0);
  const double r2 = radius * radius * (1.0 + 1e-9);
  const int reach_j = static_cast<int>(std::ceil(radius / domain.du()));
  const int reach_k = static_cast<int>(std::ceil(radius / domain.dv()));
  for (const Step& s : steps) {
    if (seen[s.cell]) continue;
    seen[s.cell] = 1;
    const Eigen::Vector2i& p = domain.grid_position(s.cell);
    for (int k = p.y() - reach_k; k <= p.y() + reach_k; ++k)
      for (int j = p.x() - reach_j; j <= p.x() + reach_j; ++j) {
        const int cell = domain.at(j, k);
        if (cell >= 0 && (domain.uv(cell) - domain.uv(s.cell)).squaredNorm() <= r2) covered[cell] = 1;
      }
  }
  int uncovered = 0;
  for (int i = 0; i < domain.size(); ++i) uncovered += domain.active(i) && !covered[i];
  return uncovered;
}

}  // namespace freecover::pattern_detail
