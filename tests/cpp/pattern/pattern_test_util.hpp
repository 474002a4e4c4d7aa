#pragma once
// Helpers for the pattern tests: uv domains from a shape predicate, checks on cell sequences.

#include "pattern/cell_domain.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

namespace freecover::pattern_test {

/// A fixed pseudo-random draw (a linear congruential generator): the same sequence on every platform.
struct Draws {
  unsigned state;
  /// The next draw in [0, n).
  int operator()(int n) {
    state = state * 1103515245u + 12345u;
    return static_cast<int>((state >> 16) % static_cast<unsigned>(n));
  }
};

/// Grid positions of the cells of a du x dv grid over [0, width] x [0, height] whose centres satisfy `inside`.
inline std::vector<Eigen::Vector2i> cells_where(double width, double height, double cell,
                                                const std::function<bool(double u, double v)>& inside) {
  std::vector<Eigen::Vector2i> jk;
  for (int k = 0; k < static_cast<int>(std::round(height / cell)); ++k)
    for (int j = 0; j < static_cast<int>(std::round(width / cell)); ++j)
      if (inside((j + 0.5) * cell, (k + 0.5) * cell)) jk.emplace_back(j, k);
  return jk;
}

/// Every pair of 4-neighbouring positions, as cell-index edges.
inline std::vector<std::pair<int, int>> neighbour_edges(const std::vector<Eigen::Vector2i>& jk) {
  std::vector<std::pair<int, int>> edges;
  for (int a = 0; a < static_cast<int>(jk.size()); ++a)
    for (int b = a + 1; b < static_cast<int>(jk.size()); ++b)
      if ((jk[a] - jk[b]).cwiseAbs().sum() == 1) edges.emplace_back(a, b);
  return edges;
}

/// Fails the test at the first pair of consecutive cells that are not linked 4-neighbours in G.
inline void expect_linked(const pattern_detail::CellDomain& domain, const std::vector<int>& cells) {
  for (std::size_t i = 1; i < cells.size(); ++i)
    if (!domain.linked(cells[i - 1], cells[i])) {
      ADD_FAILURE() << "cells " << cells[i - 1] << " and " << cells[i] << " (steps " << i - 1 << ", " << i
                    << ") are not linked in G";
      return;
    }
}

/// Largest distance from a cell of the domain to the nearest of `cells`, m (brute force).
inline double coverage_radius(const pattern_detail::CellDomain& domain, const std::vector<int>& cells) {
  double worst = 0.0;
  for (int c = 0; c < domain.size(); ++c) {
    if (!domain.active(c)) continue;
    double nearest = INFINITY;
    for (int w : cells) nearest = std::min(nearest, (domain.uv(c) - domain.uv(w)).norm());
    worst = std::max(worst, nearest);
  }
  return worst;
}

/// Separation between the turns of an Archimedean spiral through `points` (in path order) about `centre`:
/// 2 pi times the slope of r against the unwrapped polar angle, fitted by least squares over points with
/// r in [r_lo, r_hi].
inline double spiral_separation(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& centre,
                                double r_lo, double r_hi) {
  std::vector<double> phi, r;
  double unwrapped = 0.0, previous = 0.0;
  bool started = false;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d d = p - centre;
    if (d.norm() < 0.5 * r_lo) continue;  // the polar angle is noise near the centre
    const double a = std::atan2(d.y(), d.x());
    if (started) {
      double delta = a - previous;
      while (delta > M_PI) delta -= 2 * M_PI;
      while (delta < -M_PI) delta += 2 * M_PI;
      unwrapped += delta;
    } else {
      unwrapped = a;
      started = true;
    }
    previous = a;
    if (d.norm() >= r_lo && d.norm() <= r_hi) {
      phi.push_back(unwrapped);
      r.push_back(d.norm());
    }
  }
  const double n = static_cast<double>(phi.size());
  double mp = 0, mr = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) mp += phi[i] / n, mr += r[i] / n;
  double cov = 0, var = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) cov += (phi[i] - mp) * (r[i] - mr), var += (phi[i] - mp) * (phi[i] - mp);
  return 2 * M_PI * std::abs(cov / var);
}

}  // namespace freecover::pattern_test
