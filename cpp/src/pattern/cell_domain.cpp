#include "pattern/cell_domain.hpp"

#include <freecover/error.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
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
      distance_(domain.size(), 0) {}

void PathBuilder::follow(const std::vector<Eigen::Vector2d>& polyline, int pass, bool connect) {
  if (polyline.empty()) return;
  if (connect && !empty()) {
    std::vector<Eigen::Vector2d> move = resample({domain_.uv(last_cell()), polyline.front()}, sample_step_);
    move.pop_back();  // the polyline's first sample: its cell starts the pass
    append_samples(move, pass, true);
  }
  append_samples(resample(polyline, sample_step_), pass, false);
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
  if (a == b) return {};
  // A diagonal step or a projected sample needs a detour of about a cell; allow a little more than the
  // reach so that the route can follow the domain's boundary around a corner.
  const double near_radius = 2.0 * reach_ + domain_.cell_extent();
  // Breadth-first from b until a is reached: every cell one step nearer b than a cell on the way is labelled.
  ++stamp_;
  queue_.assign(1, b);
  visit_stamp_[b] = stamp_;
  distance_[b] = 0;
  bool found = false;
  for (std::size_t head = 0; head < queue_.size() && !found; ++head) {
    const int x = queue_[head];
    for (int y : domain_.links(x)) {
      if (y < 0 || visit_stamp_[y] == stamp_) continue;
      if (y != a && near && distance_to_polyline(domain_.uv(y), *near) > near_radius) continue;
      visit_stamp_[y] = stamp_;
      distance_[y] = distance_[x] + 1;
      if (y == a) found = true;
      queue_.push_back(y);
    }
  }
  if (!found) return {};
  // Walk down the distances from a, keeping the last direction where it stays shortest; the first step
  // goes along the larger component of b - a.
  const Eigen::Vector2d delta = domain_.uv(b) - domain_.uv(a);
  int slot = std::abs(delta.x()) >= std::abs(delta.y()) ? (delta.x() >= 0 ? 0 : 1) : (delta.y() >= 0 ? 2 : 3);
  std::vector<int> route;
  for (int c = a; c != b;) {
    const std::array<int, 4>& next = domain_.links(c);
    auto downhill = [&](int s) {
      return next[s] >= 0 && visit_stamp_[next[s]] == stamp_ && distance_[next[s]] == distance_[c] - 1;
    };
    if (!downhill(slot))
      for (int s = 0; s < 4; ++s)
        if (downhill(s)) {
          slot = s;
          break;
        }
    c = next[slot];
    route.push_back(c);
  }
  return route;
}

bool PathBuilder::follow_line(const Eigen::Vector2d& from, const Eigen::Vector2d& to, int pass) {
  // The line's own cells in order, -1 where it is off the domain.
  std::vector<int> crossed;
  for (const Eigen::Vector2d& p : resample({from, to}, sample_step_)) {
    const int cell = domain_.cell_at(p);
    if (crossed.empty() || cell != crossed.back()) crossed.push_back(cell);
  }
  while (!crossed.empty() && crossed.back() < 0) crossed.pop_back();
  const auto first = std::find_if(crossed.begin(), crossed.end(), [](int c) { return c >= 0; });
  if (first == crossed.end()) return false;
  if (!empty()) {
    const std::vector<int> route = shortest_path(last_cell(), *first, nullptr);
    for (std::size_t r = 0; r + 1 < route.size(); ++r) push(route[r], pass, true);
  }
  if (empty() || last_cell() != *first) push(*first, pass, false);
  bool gap = false;
  for (auto it = first + 1; it != crossed.end(); ++it) {
    if (*it < 0) {
      gap = true;
      continue;
    }
    if (!gap && domain_.linked(last_cell(), *it)) {
      push(*it, pass, false);
      continue;
    }
    const Eigen::Vector2i jump = domain_.grid_position(*it) - domain_.grid_position(last_cell());
    std::vector<int> route = shortest_path(last_cell(), *it, nullptr);
    // An oblique line crossing a cell corner: the one cell between stays on the pass.
    const bool corner = !gap && jump.cwiseAbs() == Eigen::Vector2i(1, 1) && route.size() == 2;
    if (route.empty()) {  // not connected in G: cannot happen within the largest component
      ++breaks_;
      continue;
    }
    if (!corner) detours_ += static_cast<int>(route.size()) - 1;
    for (std::size_t r = 0; r + 1 < route.size(); ++r) push(route[r], pass, !corner);
    push(*it, pass, false);
    gap = false;
  }
  return true;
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

namespace {

// Calls run(s, e) for each maximal run steps[s..e] of on-pass steps of one pass (none connecting).
template <class F>
void for_each_run(const std::vector<Step>& steps, F run) {
  for (std::size_t s = 0; s < steps.size();) {
    if (steps[s].connecting) {
      ++s;
      continue;
    }
    std::size_t e = s;
    while (e + 1 < steps.size() && !steps[e + 1].connecting && steps[e + 1].pass == steps[s].pass) ++e;
    run(s, e);
    s = e + 1;
  }
}

// The nearest on-pass step of steps[from]'s pass before `from` (`toward` -1) or after it (+1) while the steps
// keep to that pass (a detour's connecting steps carry it too), or -1.
int same_pass_step(const std::vector<Step>& steps, std::size_t from, int toward) {
  const int pass = steps[from].pass;
  for (int i = static_cast<int>(from) + toward; i >= 0 && i < static_cast<int>(steps.size()) && steps[i].pass == pass;
       i += toward)
    if (!steps[i].connecting) return i;
  return -1;
}

}  // namespace

int double_lone_steps(std::vector<Step>& steps) {
  std::vector<Step> out;
  out.reserve(steps.size());
  int doubled = 0;
  std::size_t next = 0;  // the first step of `steps` not yet in `out`
  for_each_run(steps, [&](std::size_t s, std::size_t e) {
    for (; next <= e; ++next) out.push_back(steps[next]);
    if (e == s && (same_pass_step(steps, s, -1) >= 0 || same_pass_step(steps, s, +1) >= 0)) {
      out.push_back(steps[s]);
      ++doubled;
    }
  });
  for (; next < steps.size(); ++next) out.push_back(steps[next]);
  steps = std::move(out);
  return doubled;
}

std::vector<PassEnd> pass_ends(const CellDomain& domain, const std::vector<Step>& steps, double run_out) {
  constexpr std::size_t kTangentCells = 2;  // cells back from a run's end over which its direction is taken
  std::vector<PassEnd> out;
  auto add = [&](std::size_t end, std::size_t inner, int sign) {
    const Eigen::Vector2d d = sign * (domain.uv(steps[end].cell) - domain.uv(steps[inner].cell));
    if (d.norm() > 0) out.push_back({end, inner, d.normalized(), run_out, run_out, sign});
  };
  for_each_run(steps, [&](std::size_t s, std::size_t e) {
    if (e == s) return;
    const bool doubled = e == s + 1 && steps[s].cell == steps[e].cell;  // a lone step: the pass's line through it
    int after = doubled ? same_pass_step(steps, e, +1) : static_cast<int>(s + std::min(e - s, kTangentCells));
    int before = doubled ? same_pass_step(steps, s, -1) : static_cast<int>(e - std::min(e - s, kTangentCells));
    // A lone step with its pass on one side only: the end on that side runs on along the same line.
    int after_sign = 1, before_sign = 1;
    if (after < 0) after = before, after_sign = -1;
    if (before < 0) before = after, before_sign = -1;
    if ((s == 0 || steps[s - 1].connecting) && after >= 0) add(s, after, after_sign);
    if ((e + 1 == steps.size() || steps[e + 1].connecting) && before >= 0) add(e, before, before_sign);
  });
  return out;
}

namespace {

// Where `cell` lies from `end`'s line: `along` it (m, uv, from the end's cell centre) and the shortest run-out
// whose tip comes within `radius` of the cell (along - sqrt(radius^2 - across^2)); NaN where the cell lies
// farther than radius from the line.
struct Reach {
  double along = 0.0;
  double need = std::numeric_limits<double>::quiet_NaN();
};
Reach line_reach(const CellDomain& domain, const std::vector<Step>& steps, const PassEnd& end, int cell, double radius) {
  const Eigen::Vector2d rel = domain.uv(cell) - domain.uv(steps[end.step].cell);
  Reach r;
  r.along = rel.dot(end.direction);
  const double slack2 = radius * radius - (rel.squaredNorm() - r.along * r.along);  // radius^2 - across^2
  if (slack2 > 0) r.need = r.along - std::sqrt(slack2);
  return r;
}

}  // namespace

void extend_ends_to_cover(const CellDomain& domain, const std::vector<Step>& steps, double radius,
                          double max_length, std::vector<PassEnd>& ends, double margin) {
  for (int cell : uncovered_cells(domain, pass_segments(domain, steps, ends), radius)) {
    double best = std::numeric_limits<double>::infinity();
    PassEnd* chosen = nullptr;
    for (PassEnd& end : ends) {
      const Reach r = line_reach(domain, steps, end, cell, radius);
      if (r.along <= 0 || std::isnan(r.need)) continue;
      const double need = r.need;
      if (need + margin <= end.length) {  // an end lengthened for an earlier cell reaches this one too
        chosen = nullptr;
        break;
      }
      if (need < best) {
        best = need;
        chosen = &end;
      }
    }
    if (chosen && best <= max_length) chosen->length = chosen->sprayed = std::min(best + margin, max_length);
  }
}

void trim_lone_sprays(const CellDomain& domain, const std::vector<Step>& steps, double radius, double du, double dv,
                      std::vector<PassEnd>& ends, double margin) {
  const auto lone = [&](const PassEnd& end) {
    const std::size_t i = end.step;
    return (i > 0 && steps[i - 1].cell == steps[i].cell && !steps[i - 1].connecting) ||
           (i + 1 < steps.size() && steps[i + 1].cell == steps[i].cell && !steps[i + 1].connecting);
  };
  const std::vector<int> before = uncovered_cells(domain, pass_segments(domain, steps, ends), radius);
  for (PassEnd& end : ends)
    if (lone(end))
      end.sprayed = std::min(end.length, 0.5 * (std::abs(end.direction.x()) * du + std::abs(end.direction.y()) * dv));
  const double inner = radius - margin;
  for (int cell : uncovered_cells(domain, pass_segments(domain, steps, ends), radius)) {
    if (std::binary_search(before.begin(), before.end(), cell)) continue;  // no end covered it before either
    PassEnd* chosen = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (PassEnd& end : ends) {
      if (!lone(end)) continue;
      const Eigen::Vector2d& p = domain.uv(steps[end.step].cell);
      if (distance_to_polyline(domain.uv(cell), {p, p + end.length * end.direction}) > radius) continue;
      const Reach r = line_reach(domain, steps, end, cell, inner);
      const double need = std::isnan(r.need) ? end.length : std::min(end.length, r.need + margin);
      if (need <= end.sprayed) {  // an end sprayed farther for an earlier cell reaches this one too
        chosen = nullptr;
        break;
      }
      if (need < best) {
        best = need;
        chosen = &end;
      }
    }
    if (chosen) chosen->sprayed = best;
  }
}

std::vector<Segment> pass_segments(const CellDomain& domain, const std::vector<Step>& steps,
                                   const std::vector<PassEnd>& ends) {
  std::vector<Segment> out;
  for_each_run(steps, [&](std::size_t s, std::size_t e) {
    if (e == s) out.emplace_back(domain.uv(steps[s].cell), domain.uv(steps[s].cell));
    for (std::size_t i = s; i < e; ++i) out.emplace_back(domain.uv(steps[i].cell), domain.uv(steps[i + 1].cell));
  });
  for (const PassEnd& end : ends) {
    const Eigen::Vector2d& p = domain.uv(steps[end.step].cell);
    if (end.sprayed > 0) out.emplace_back(p, p + end.sprayed * end.direction);
  }
  return out;
}

std::vector<Segment> pass_segments(const CellDomain& domain, const std::vector<Step>& steps, double run_out) {
  return pass_segments(domain, steps, pass_ends(domain, steps, run_out));
}

std::vector<int> uncovered_cells(const CellDomain& domain, const std::vector<Segment>& segments, double radius) {
  std::vector<char> covered(domain.size(), 0);
  const double r2 = radius * radius * (1.0 + 1e-9);
  const Eigen::Vector2d reach(radius, radius);
  for (const auto& [a, b] : segments) {
    const std::vector<Eigen::Vector2d> segment{a, b};
    const Eigen::Vector2i lo = domain.position_of(a.cwiseMin(b) - reach);
    const Eigen::Vector2i hi = domain.position_of(a.cwiseMax(b) + reach);
    for (int k = lo.y(); k <= hi.y(); ++k)
      for (int j = lo.x(); j <= hi.x(); ++j) {
        const int cell = domain.at(j, k);
        if (cell >= 0 && !covered[cell]) {
          const double d = distance_to_polyline(domain.uv(cell), segment);
          covered[cell] = d * d <= r2;
        }
      }
  }
  std::vector<int> out;
  for (int i = 0; i < domain.size(); ++i)
    if (domain.active(i) && !covered[i]) out.push_back(i);
  return out;
}

}  // namespace freecover::pattern_detail
