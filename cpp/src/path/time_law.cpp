#include "path/time_law.hpp"

#include <algorithm>
#include <cmath>

namespace freecover::detail {

TimeLaw::TimeLaw(std::vector<double> grid, const std::vector<double>& x, double width)
    : s_(std::move(grid)), width_(width) {
  const size_t n = s_.size();
  sd_.resize(n);
  for (size_t i = 0; i < n; ++i) sd_[i] = std::sqrt(std::max(x[i], 0.0));
  u_.assign(n, 0.0);
  t_.assign(n, 0.0);
  area_.assign(n, 0.0);
  for (size_t i = 0; i + 1 < n; ++i) {
    const double delta = s_[i + 1] - s_[i];
    const double dt = 2 * delta / (sd_[i] + sd_[i + 1]);
    u_[i] = (sd_[i + 1] - sd_[i]) / dt;  // = (x_i+1 - x_i) / (2 delta)
    t_[i + 1] = t_[i] + dt;
    area_[i + 1] = area_[i] + s_[i] * dt + sd_[i] * dt * dt / 2 + u_[i] * dt * dt * dt / 6;
  }
}

TimeLaw::Raw TimeLaw::raw(double t) const {
  if (t <= 0) return {s_.front(), 0.0, 0.0, s_.front() * t};
  if (t >= t_.back()) return {s_.back(), 0.0, 0.0, area_.back() + s_.back() * (t - t_.back())};
  const size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
  const double tau = t - t_[i];
  return {s_[i] + sd_[i] * tau + u_[i] * tau * tau / 2, sd_[i] + u_[i] * tau, u_[i],
          area_[i] + s_[i] * tau + sd_[i] * tau * tau / 2 + u_[i] * tau * tau * tau / 6};
}

PathState TimeLaw::at(double t) const {
  if (t <= 0) return {s_.front(), 0.0, 0.0, 0.0};
  if (t >= duration()) return {s_.back(), 0.0, 0.0, 0.0};  // exactly, not through the areas' round-off
  const Raw a = raw(t);
  if (width_ <= 0) return {a.s, a.sd, a.u, 0.0};
  const Raw b = raw(t - width_);
  return {(a.area - b.area) / width_, (a.s - b.s) / width_, (a.sd - b.sd) / width_, (a.u - b.u) / width_};
}

double TimeLaw::time_of(double s) const {
  double lo = 0.0, hi = duration();
  for (int k = 0; k < 100 && hi - lo > 1e-12 * std::max(1.0, hi); ++k) {
    const double mid = 0.5 * (lo + hi);
    (at(mid).s < s ? lo : hi) = mid;
  }
  return hi;
}

}  // namespace freecover::detail
