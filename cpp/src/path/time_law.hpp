#pragma once
// The time law s(t) of a TOPP-RA profile (x = sdot^2 on a grid, u constant per interval), filtered by
// a moving average of width w in time: s_w(t) = (1/w) * integral of s over [t - w, t]. Then
// sdot_w(t) = (s(t) - s(t - w)) / w, sddot_w = (sdot(t) - sdot(t - w)) / w and
// sdddot_w = (u(t) - u(t - w)) / w: the acceleration of the path parameter becomes continuous and its
// jerk bounded by (largest change of u) / w, the speeds and accelerations stay within the range of
// the raw profile's over the window, and the motion lasts w longer, still at rest at both ends.

#include <vector>

namespace freecover::detail {

/// s and its first three time derivatives (m, m/s, m/s^2, m/s^3).
struct PathState {
  double s = 0, sd = 0, sdd = 0, sddd = 0;
};

class TimeLaw {
 public:
  /// grid s_0 < ... < s_N (m), x_i >= 0 with x_0 = x_N = 0 and no two neighbours zero; width >= 0 (s; 0: no filter).
  TimeLaw(std::vector<double> grid, const std::vector<double>& x, double width);

  double duration() const { return t_.back() + width_; }
  double width() const { return width_; }
  /// The filtered state at time t in [0, duration()] (clamped).
  PathState at(double t) const;
  /// The raw profile's s at raw time t (clamped): a sample at filtered time t depends on the raw
  /// profile over [t - width, t].
  double raw_s(double t) const { return raw(t).s; }
  /// The filtered time at which s_w reaches s (bisection; s_w does not decrease).
  double time_of(double s) const;

 private:
  struct Raw {
    double s, sd, u, area;  // area: integral of s from 0 to t
  };
  Raw raw(double t) const;

  std::vector<double> s_, sd_, u_, t_, area_;
  double width_;
};

}  // namespace freecover::detail
