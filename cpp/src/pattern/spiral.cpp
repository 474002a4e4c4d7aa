#include "pattern/patterns.hpp"
#include "geometry/angle.hpp"

#include <algorithm>
#include <cmath>

namespace freecover::pattern_detail {

namespace {

using detail::kPi;

using Turn = std::vector<Eigen::Vector2d>;

// Turns of the arm r = separation * phi / (2 pi) about `centre`, rotated by `phase`, from r = 0 out to
// r_end, sampled every `step` metres of arc (about).
std::vector<Turn> spiral_arm(const Eigen::Vector2d& centre, double separation, double phase, double r_end,
                             double step) {
  const double b = separation / (2.0 * kPi);  // dr / dphi
  const double phi_end = r_end / b;
  std::vector<Turn> turns(1);
  for (double phi = 0.0;; phi += step / std::hypot(b * phi, b)) {
    const double clamped = std::min(phi, phi_end);
    const int turn = static_cast<int>(clamped / (2.0 * kPi));
    while (static_cast<int>(turns.size()) <= turn) turns.push_back({turns.back().back()});
    turns[turn].push_back(centre + b * clamped * Eigen::Vector2d(std::cos(clamped + phase), std::sin(clamped + phase)));
    if (phi >= phi_end) break;
  }
  return turns;
}

std::vector<Turn> inward(std::vector<Turn> turns) {
  std::reverse(turns.begin(), turns.end());
  for (Turn& t : turns) std::reverse(t.begin(), t.end());
  return turns;
}

}  // namespace

SpiralSteps spiral_steps(const CellDomain& domain, double spacing, bool dual) {
  SpiralSteps out;
  int active = 0;
  for (int i = 0; i < domain.size(); ++i)
    if (domain.active(i)) {
      out.centre += domain.uv(i);
      ++active;
    }
  out.centre /= std::max(active, 1);
  double r_max = 0.0;
  for (int i = 0; i < domain.size(); ++i)
    if (domain.active(i)) r_max = std::max(r_max, (domain.uv(i) - out.centre).norm());

  // Out to half a spacing beyond the farthest cell: the last turn then runs along the boundary (samples
  // within spacing / 2 of the domain are projected onto it), so that the rim is covered too.
  const double r_end = r_max + 0.5 * spacing;
  const double step = std::min(domain.du(), domain.dv()) / 3.0;
  std::vector<Turn> turns;
  if (dual) {
    turns = inward(spiral_arm(out.centre, 2.0 * spacing, 0.0, r_end, step));
    for (Turn& t : spiral_arm(out.centre, 2.0 * spacing, kPi, r_end, step)) turns.push_back(std::move(t));
  } else {
    turns = spiral_arm(out.centre, spacing, 0.0, r_end, step);
  }

  PathBuilder path(domain, 0.5 * spacing);
  for (const Turn& turn : turns) {
    const bool was_empty = path.empty();
    path.follow(turn, out.passes, false);
    if (!was_empty || !path.empty()) ++out.passes;  // turns wholly off the domain before the start are no passes
  }
  out.steps = path.steps();
  out.breaks = path.breaks();
  out.detours = path.detours();
  return out;
}

}  // namespace freecover::pattern_detail
