#include <freecover/error.hpp>
#include <freecover/path/trajectory_timer.hpp>

#include "path/joint_curve.hpp"
#include "geometry/angle.hpp"
#include "text.hpp"
#include "path/time_law.hpp"
#include "path/toppra.hpp"

#include <algorithm>
#include <sstream>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace freecover {
namespace {

constexpr double kGridStep = 0.004;         // m of path parameter between TOPP-RA grid points, at most
constexpr double kJointWeight = 0.01;       // m/rad: the parameter's growth per radian where the spot stands still
constexpr double kMinKnotStep = 1e-9;       // m: closer knots are one (a repeated configuration)
constexpr double kJerkWindowFactor = 1.25;  // filter width over 2 a_max / j_max of the joint that needs the widest
constexpr int kMaxRescaleRounds = 10;       // local limit lowering; then a uniform slowdown
constexpr double kRescaleMargin = 1.02;     // lower 2 % beyond the excess so the rounds settle
// The uniform slowdown's tries and its largest factor: an excess that does not shrink as time stretches
// (a kink the sampled differences see at any speed) must end in a fault, not a loop.
constexpr int kMaxStretches = 20;
constexpr double kMaxStretch = 100.0;
// The most samples one trajectory may have (about 300 bytes each; 2.8 h at 10 ms): a profile that
// would need more has stalled (comes to rest before the end, so an interval takes "forever") or runs
// under limits far too low, and sampling it would exhaust the memory.
constexpr double kMaxSamples = 1e6;
constexpr double kLimitSlack = 1e-9;        // relative round-off accepted when the samples are checked
constexpr double kOnSpeedBand = 0.05;       // +-5 %: the spot is on speed
// A corner blend under a sample that breaks alpha or the offset is cut to this share of its width, up to
// kMaxNarrowings times (0.25^6: 1/4096 of it), each time the path retimed: the curve tends to the
// straight lines Stage B checked.
constexpr double kNarrowing = 0.25;
constexpr int kMaxNarrowings = 6;
// The share a blend under a sample that collides is cut to at once (the least the rounds above reach).
const double kLeastShare = detail::kBlendShare * std::pow(kNarrowing, kMaxNarrowings);
using detail::degrees;
using detail::format;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

void validate(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints, const std::vector<int>& spray,
              const TimingOptions& options) {
  auto fail = [](const std::string& what) { throw InvalidInputError("time_trajectory: " + what); };
  if (joints.empty()) fail("the joint path is empty");
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].size() != robot.dof())
      fail("joints[" + std::to_string(i) + "] has " + std::to_string(joints[i].size()) + " entries, the robot has " +
           std::to_string(robot.dof()) + " joints");
    if (!joints[i].allFinite()) fail("joints[" + std::to_string(i) + "] has non-finite entries");
  }
  if (!spray.empty() && spray.size() != joints.size())
    fail("spray has " + std::to_string(spray.size()) + " entries for " + std::to_string(joints.size()) + " waypoints");
  if (!(options.speed > 0) || !std::isfinite(options.speed))
    fail("speed must be a positive number of m/s, got " + std::to_string(options.speed));
  if (!(options.sample_period > 0) || !std::isfinite(options.sample_period))
    fail("sample_period must be a positive number of s, got " + std::to_string(options.sample_period));
  if (!(options.offset >= 0) || !std::isfinite(options.offset))
    fail("offset must be >= 0 m, got " + std::to_string(options.offset));
  if (!(options.max_angle >= 0) || !(options.offset_tolerance >= 0))
    fail("max_angle and offset_tolerance must be >= 0, got " + std::to_string(options.max_angle) + " rad and " +
         std::to_string(options.offset_tolerance) + " m");
}

// What sample k breaks of the standoff band and alpha, or empty (also where its axis misses the part).
std::string violation(const Trajectory& t, size_t k, double offset, double tolerance, double max_angle) {
  if (!std::isfinite(t.offset[k])) return {};  // off the part (past an edge): nothing to hold there
  if (std::abs(t.offset[k] - offset) > tolerance)
    return format("the tool axis meets the surface at %.1f mm, outside the standoff %.1f +- %.1f mm", 1e3 * t.offset[k],
                  1e3 * offset, 1e3 * tolerance);
  if (t.psi[k] > max_angle + 1e-9)
    return format("the tool axis tilts %.2f deg from the surface normal, over max_angle %.2f deg", degrees(t.psi[k]),
                  degrees(max_angle));
  return {};
}

// The path parameter at the waypoints: spot travel, plus a little joint travel so that a move that
// turns the tool about its spot still advances (repeated configurations share one knot).
struct Knots {
  std::vector<double> s;
  std::vector<int> of_waypoint;    // knot of each waypoint
  Eigen::MatrixXd values;          // joints at the knots
  std::vector<int> segment_spray;  // per knot interval: 1 when both of its waypoints spray
  bool still = false;              // every waypoint at one configuration
};

// What the samples are checked against: one excess of a limit.
struct Excess {
  Eigen::Index sample;
  int order;     // 1 velocity, 2 acceleration, 3 jerk: time scaling by k divides it by k^order
  double ratio;  // value / limit, > 1
};

const char* rate_name(int order) { return order == 1 ? "velocity" : order == 2 ? "acceleration" : "jerk"; }

class Timer {
 public:
  Timer(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints, const std::vector<int>& spray,
        const TimingOptions& options, const SpotFunction& spot)
      : robot_(robot), limits_(robot.limits()), options_(options), spot_(spot),
        standoff_(standoff_spot(options.offset)), knots_(make_knots(joints, spray)),
        shares_(knots_.s.size(), detail::kBlendShare), curve_(knots_.s, knots_.values, shares_),
        width_(filter_width()) {
    make_grid();
    evaluate_grid();
  }

  std::string describe(const Excess& e, const Trajectory& t) const {
    std::ostringstream text;
    text << "the " << rate_name(e.order) << " limit is exceeded " << e.ratio << "x at t = "
         << t.time[static_cast<std::size_t>(e.sample)] << " s (sample " << e.sample << ") even slowed down uniformly";
    return text.str();
  }

  Trajectory run() {
    if (knots_.still) return still();
    Trajectory out = time_path();
    for (int round = 0; round < kMaxNarrowings && narrow_blends(out); ++round) {
      const int narrowed = out.narrowed_blends;
      curve_ = detail::JointCurve(knots_.s, knots_.values, shares_);
      evaluate_grid();
      out = time_path();
      out.narrowed_blends = narrowed;
    }
    return out;
  }

 private:
  // Narrows the blends that hold an on-part sample breaking alpha or the offset; false when none does
  // (or no check was asked for). Counts the blends narrowed in out.narrowed_blends.
  bool narrow_blends(Trajectory& out) {
    const bool judged = options_.max_angle > 0;
    if (!judged && !options_.collides) return false;
    const std::vector<char> painted = painted_samples(out);
    std::vector<int> narrow, collide;  // a collision narrows its blends to the least share in one round
    const auto narrow_at = [&](std::vector<int>& knots, size_t k) {
      const int knot = curve_.blend_at(sample_s_[k]);
      if (knot >= 0 && (knots.empty() || knots.back() != knot)) knots.push_back(knot);
    };
    for (size_t k = 0; k < out.time.size(); ++k) {
      if (judged && painted[k] && !violation(out, k, options_.offset, options_.offset_tolerance, options_.max_angle).empty())
        narrow_at(narrow, k);
      if (options_.collides && k + 1 < out.time.size() && options_.collides(out, k)) {
        narrow_at(collide, k);
        narrow_at(collide, k + 1);
      }
    }
    std::sort(narrow.begin(), narrow.end());
    narrow.erase(std::unique(narrow.begin(), narrow.end()), narrow.end());
    for (int knot : narrow) shares_[static_cast<size_t>(knot)] *= kNarrowing;
    for (int knot : collide) {  // (a knot already there is left as it is: no retiming for it)
      double& share = shares_[static_cast<size_t>(knot)];
      if (share <= kLeastShare) continue;
      share = kLeastShare;
      if (std::find(narrow.begin(), narrow.end(), knot) == narrow.end()) narrow.push_back(knot);
    }
    out.narrowed_blends += static_cast<int>(narrow.size());
    return !narrow.empty();
  }

  // The time-optimal profile within the rate limits (locally lowered, then uniformly stretched where
  // samples exceed them), sampled and measured.
  Trajectory time_path() {
    std::vector<double> scale(grid_.size(), 1.0);  // local time scale: limits / scale^order
    Trajectory out;
    int rounds = 0;
    for (int round = 0;; ++round) {
      const detail::TimeLaw law(grid_, detail::toppra(grid_, stages(scale)), width_);
      if (!(law.duration() / options_.sample_period <= kMaxSamples)) return stalled(law.duration());
      out = sample(law, 1.0);
      const std::vector<Excess> excess = excesses(out);
      if (excess.empty()) break;
      if (round + 1 < kMaxRescaleRounds) {
        lower_limits(law, out, excess, scale);
        rounds = round + 1;
        continue;
      }
      // Uniform time scaling keeps the path and scales every derivative, so the largest excess
      // sets the factor (the stretched samples fall elsewhere, so they are checked again).
      double factor = 1.0;
      std::vector<Excess> left = excess;
      for (int stretch = 0; !left.empty() && stretch < kMaxStretches; ++stretch, left = excesses(out)) {
        // The excess is measured on the samples already stretched by `factor`: stretch further by it.
        double more = 1.0;
        for (const Excess& e : left) more = std::max(more, std::pow(e.ratio, 1.0 / e.order) * kRescaleMargin);
        factor *= more;
        if (!std::isfinite(factor) || factor > kMaxStretch || law.duration() * factor / options_.sample_period > kMaxSamples)
          break;
        out = sample(law, factor);
      }
      out.stretch = factor;
      if (!left.empty()) out.fault = describe(left.front(), out);
      break;
    }
    out.rescale_rounds = rounds;
    measure_spot(out);
    return out;
  }

  // A profile too long to sample: the first waypoint at rest, and the fault.
  Trajectory stalled(double duration) const {
    Trajectory out = still();
    out.fault = format("the time-optimal profile would last %.3g s, more than %.0f samples: it stalls before "
                       "the end of the path or the joint limits are far too low", duration, kMaxSamples);
    return out;
  }

  // Every waypoint at one configuration: one sample at rest.
  Trajectory still() const {
    Trajectory out;
    out.time = {0.0};
    out.q = knots_.values.topRows(1);
    out.dq = out.ddq = out.jerk = Eigen::MatrixXd::Zero(1, robot_.dof());
    out.spray = {0};
    out.waypoint_time.assign(knots_.of_waypoint.size(), 0.0);
    measure_spot(out);
    return out;
  }

  Spot spot_or_standoff(const Eigen::Isometry3d& tcp) const {
    if (spot_) {
      if (const std::optional<Spot> hit = spot_(tcp)) return *hit;
    }
    return *standoff_(tcp);
  }
  Eigen::Isometry3d tcp(const Eigen::VectorXd& q) const { return robot_.fk(q) * options_.tool; }

  Knots make_knots(const std::vector<Eigen::VectorXd>& joints, const std::vector<int>& spray) const {
    Knots k;
    std::vector<Eigen::VectorXd> values;
    std::vector<int> last_waypoint;  // of each knot
    Eigen::Vector3d previous = spot_or_standoff(tcp(joints[0])).point;
    for (size_t i = 0; i < joints.size(); ++i) {
      const Eigen::Vector3d here = spot_or_standoff(tcp(joints[i])).point;
      const double step = i == 0 ? 0.0
                                 : std::hypot((here - previous).norm(), kJointWeight * (joints[i] - values.back()).norm());
      previous = here;
      if (i > 0 && step < kMinKnotStep) {
        last_waypoint.back() = static_cast<int>(i);
      } else {
        if (i > 0) {
          const bool both = spray.empty() || (spray[last_waypoint.back()] != 0 && spray[i] != 0);
          k.segment_spray.push_back(both ? 1 : 0);
        }
        k.s.push_back(i == 0 ? 0.0 : k.s.back() + step);
        values.push_back(joints[i]);
        last_waypoint.push_back(static_cast<int>(i));
      }
      k.of_waypoint.push_back(static_cast<int>(k.s.size()) - 1);
    }
    k.still = k.s.size() == 1;
    if (k.still) {  // nothing moves, but a curve needs two knots
      k.s.push_back(kMinKnotStep);
      values.push_back(values.back());
      k.segment_spray.push_back(0);
    }
    k.values.resize(static_cast<Eigen::Index>(values.size()), robot_.dof());
    for (size_t i = 0; i < values.size(); ++i) k.values.row(static_cast<Eigen::Index>(i)) = values[i].transpose();
    return k;
  }

  // Enough width that a swing of u from the largest acceleration to the largest deceleration of one
  // joint stays under its jerk limit: |q' du| / w <= 2 a_max / w.
  double filter_width() const {
    double width = 0.0;
    for (int j = 0; j < robot_.dof(); ++j)
      if (std::isfinite(limits_.acceleration[j]) && std::isfinite(limits_.jerk[j]))
        width = std::max(width, kJerkWindowFactor * 2.0 * limits_.acceleration[j] / limits_.jerk[j]);
    return width;
  }

  // TOPP-RA grid: each knot interval cut into pieces of at most kGridStep.
  void make_grid() {
    const std::vector<double>& s = knots_.s;
    for (size_t k = 0; k + 1 < s.size(); ++k) {
      const int pieces = std::max(1, static_cast<int>(std::ceil((s[k + 1] - s[k]) / kGridStep)));
      for (int p = 0; p < pieces; ++p) grid_.push_back(s[k] + (s[k + 1] - s[k]) * p / pieces);
    }
    grid_.push_back(s.back());
  }

  // The curve at the grid points and the spot's rate of travel there.
  void evaluate_grid() {
    const size_t n = grid_.size();
    points_.clear();
    std::vector<Eigen::Vector3d> spots(n);
    for (size_t i = 0; i < n; ++i) {
      points_.push_back(curve_.at(grid_[i]));
      spots[i] = spot_or_standoff(tcp(points_[i].q)).point;
    }
    // The cap holds at a grid point on a spraying interval or at its end; the rate there is the
    // largest of the half-interval chords' on either side (a ray at each interval's middle too), so
    // the spot keeps under the cap between grid points as well.
    capped_.assign(n, 0);
    spot_rate_.assign(n, 0.0);
    for (size_t i = 0; i + 1 < n; ++i) {
      const double middle = 0.5 * (grid_[i] + grid_[i + 1]), half = 0.5 * (grid_[i + 1] - grid_[i]);
      const Eigen::Vector3d mid = spot_or_standoff(tcp(curve_.at(middle).q)).point;
      const double rate = std::max((mid - spots[i]).norm(), (spots[i + 1] - mid).norm()) / half;
      spot_rate_[i] = std::max(spot_rate_[i], rate);
      spot_rate_[i + 1] = std::max(spot_rate_[i + 1], rate);
      if (knots_.segment_spray[curve_.segment_at(middle)]) capped_[i] = capped_[i + 1] = 1;
    }
    widen_cap();
  }

  // The filter averages the speed over the window behind each instant, so an uncapped approach
  // would carry its speed a little into the pass: the cap reaches past each end of a pass by a
  // couple of grid steps, or the distance the spot covers at the cap in two windows if that is longer.
  void widen_cap() {
    const double reach = std::max(2 * kGridStep, 2 * options_.speed * width_);
    std::vector<char> widened = capped_;
    const size_t n = grid_.size();
    for (size_t i = 0; i < n; ++i) {
      if (!capped_[i]) continue;
      for (size_t j = i; j-- > 0 && grid_[i] - grid_[j] <= reach && !capped_[j];) widened[j] = 1;
      for (size_t j = i + 1; j < n && grid_[j] - grid_[i] <= reach && !capped_[j]; ++j) widened[j] = 1;
    }
    capped_ = std::move(widened);
  }

  std::vector<detail::StageConstraints> stages(const std::vector<double>& scale) const {
    std::vector<detail::StageConstraints> out(grid_.size());
    for (size_t i = 0; i < grid_.size(); ++i) {
      const detail::CurvePoint& p = points_[i];
      detail::StageConstraints& c = out[i];
      c.a = p.d1;
      c.b = p.d2;
      c.hi = limits_.acceleration / (scale[i] * scale[i]);
      c.lo = -c.hi;
      double x_max = std::numeric_limits<double>::infinity();
      for (int j = 0; j < robot_.dof(); ++j) {
        const double rate = std::abs(p.d1[j]);
        if (rate > 0) x_max = std::min(x_max, std::pow(limits_.velocity[j] / scale[i] / rate, 2));
      }
      if (capped_[i] && spot_rate_[i] > 0) x_max = std::min(x_max, std::pow(options_.speed / scale[i] / spot_rate_[i], 2));
      c.x_max = x_max;
    }
    return out;
  }

  // The samples of the time law stretched by `stretch` (>= 1).
  Trajectory sample(const detail::TimeLaw& law, double stretch) {
    Trajectory out;
    const double duration = law.duration() * stretch;
    const long count = static_cast<long>(std::floor(duration / options_.sample_period + 1e-9)) + 1;
    for (long k = 0; k < count; ++k) out.time.push_back(k * options_.sample_period);
    if (duration - out.time.back() > 1e-9 * std::max(1.0, duration)) out.time.push_back(duration);
    else out.time.back() = duration;
    const Eigen::Index n = static_cast<Eigen::Index>(out.time.size());
    const int dof = robot_.dof();
    out.q.resize(n, dof);
    out.dq.resize(n, dof);
    out.ddq.resize(n, dof);
    out.jerk.resize(n, dof);
    out.spray.resize(n);
    sample_s_.resize(static_cast<size_t>(n));
    for (Eigen::Index k = 0; k < n; ++k) {
      const detail::PathState st = law.at(out.time[k] / stretch);
      sample_s_[static_cast<size_t>(k)] = st.s;
      const double sd = st.sd / stretch, sdd = st.sdd / (stretch * stretch), sddd = st.sddd / std::pow(stretch, 3);
      const detail::CurvePoint p = curve_.at(st.s);
      out.q.row(k) = p.q.transpose();
      out.dq.row(k) = (p.d1 * sd).transpose();
      out.ddq.row(k) = (p.d2 * sd * sd + p.d1 * sdd).transpose();
      out.jerk.row(k) = (p.d3 * sd * sd * sd + 3 * p.d2 * sd * sdd + p.d1 * sddd).transpose();
      out.spray[k] = knots_.segment_spray[curve_.segment_at(st.s)];
    }
    out.waypoint_time.resize(knots_.of_waypoint.size());
    for (size_t i = 0; i < knots_.of_waypoint.size(); ++i) {
      const int knot = knots_.of_waypoint[i];
      out.waypoint_time[i] = knot == 0 ? 0.0
                             : knot + 1 == static_cast<int>(knots_.s.size()) ? duration
                                                                             : law.time_of(knots_.s[knot]) * stretch;
    }
    return out;
  }

  std::vector<Excess> excesses(const Trajectory& t) const {
    std::vector<Excess> out;
    auto consider = [&](Eigen::Index k, int order, double value, double limit) {
      const double ratio = std::abs(value) / limit;  // an infinite limit gives 0
      if (ratio > 1.0 + kLimitSlack) out.push_back({k, order, ratio});
    };
    for (Eigen::Index k = 0; k < t.q.rows(); ++k)
      for (int j = 0; j < robot_.dof(); ++j) {
        consider(k, 1, t.dq(k, j), limits_.velocity[j]);
        consider(k, 2, t.ddq(k, j), limits_.acceleration[j]);
        consider(k, 3, t.jerk(k, j), limits_.jerk[j]);
        if (k > 0) consider(k, 3, (t.ddq(k, j) - t.ddq(k - 1, j)) / (t.time[k] - t.time[k - 1]), limits_.jerk[j]);
      }
    return out;
  }

  // Lowers the limits at the grid points the offending samples depend on: the raw profile over the
  // filter window before each sample (and the sample before it, for the jerk between samples).
  void lower_limits(const detail::TimeLaw& law, const Trajectory& t, const std::vector<Excess>& excess,
                    std::vector<double>& scale) const {
    std::vector<double> factor(grid_.size(), 1.0);
    for (const Excess& e : excess) {
      const double t_hi = t.time[e.sample];
      const double t_lo = t.time[std::max<Eigen::Index>(e.sample - 1, 0)] - law.width();
      const auto first = std::lower_bound(grid_.begin(), grid_.end(), law.raw_s(t_lo)) - grid_.begin();
      const auto last = std::upper_bound(grid_.begin(), grid_.end(), law.raw_s(t_hi)) - grid_.begin();
      const double f = std::pow(e.ratio, 1.0 / e.order) * kRescaleMargin;
      for (auto i = std::max<std::ptrdiff_t>(first - 1, 0); i <= std::min<std::ptrdiff_t>(last, grid_.size() - 1); ++i)
        factor[i] = std::max(factor[i], f);
    }
    for (size_t i = 0; i < grid_.size(); ++i) scale[i] *= factor[i];
  }

  void measure_spot(Trajectory& t) const {
    const Eigen::Index n = t.q.rows();
    t.spot = Eigen::MatrixXd::Constant(n, 3, kNaN);
    t.spot_speed.assign(n, kNaN);
    t.psi.assign(n, kNaN);
    t.offset.assign(n, kNaN);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Isometry3d pose = tcp(t.q.row(k).transpose());
      const std::optional<Spot> hit = spot_ ? spot_(pose) : standoff_(pose);
      if (!hit) continue;
      t.spot.row(k) = hit->point.transpose();
      t.psi[k] = spot_tilt(pose, *hit);
      t.offset[k] = hit->distance;
    }
    if (n > 0) t.spot_speed[0] = std::isnan(t.spot(0, 0)) ? kNaN : 0.0;
    for (Eigen::Index k = 1; k < n; ++k)
      t.spot_speed[k] = (t.spot.row(k) - t.spot.row(k - 1)).norm() / (t.time[k] - t.time[k - 1]);
    summarise(t);
  }

  // within_5pct_on_pass, min_on_pass and the slowdown runs, over the steps between two painted samples:
  // past the part's edge, where the axis misses it, the gun speeds up and slows down unseen.
  void summarise(Trajectory& t) const {
    const double v = options_.speed;
    const Eigen::Index n = t.q.rows();
    const std::vector<char> painted = painted_samples(t);
    auto on_pass = [&](Eigen::Index k) { return k > 0 && painted[k] && painted[k - 1]; };
    auto on_speed = [&](Eigen::Index k) { return std::abs(t.spot_speed[k] - v) <= kOnSpeedBand * v; };
    auto slow = [&](Eigen::Index k) { return t.spot_speed[k] < (1 - kOnSpeedBand) * v; };
    double length = 0, within = 0;
    for (Eigen::Index k = 1; k < n; ++k) {
      if (!on_pass(k)) continue;
      const double step = t.spot_speed[k] * (t.time[k] - t.time[k - 1]);
      length += step;
      if (on_speed(k)) within += step;
    }
    t.within_5pct_on_pass = length > 0 ? within / length : 1.0;
    // The start from rest and the final stop: before the spot first reaches speed, after it last has it.
    Eigen::Index first = 1, last = n - 1;
    while (first < n && !(std::isfinite(t.spot_speed[first]) && !slow(first))) ++first;
    while (last > first && !(std::isfinite(t.spot_speed[last]) && !slow(last))) --last;
    if (first >= n) first = 1, last = n - 1;  // never at speed: all of it is slowed
    t.min_on_pass = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = first; k <= last; ++k) {
      if (!on_pass(k)) continue;
      t.min_on_pass = std::min(t.min_on_pass, t.spot_speed[k]);
      if (!slow(k)) continue;
      Slowdown run;
      run.from_waypoint = waypoint_before(t, t.time[k - 1]);
      run.speed = t.spot_speed[k];
      const Eigen::Index start = k;
      for (; k <= last && on_pass(k) && slow(k); ++k) run.speed = std::min(run.speed, t.spot_speed[k]);
      run.to_waypoint = std::max(run.from_waypoint + 1, waypoint_before(t, t.time[k - 1]) + 1);
      run.to_waypoint = std::min<int>(run.to_waypoint, static_cast<int>(t.waypoint_time.size()) - 1);
      run.limit = most_used_limit(t, start - 1, k - 1);
      run.reason = slowdown_reason(t, painted, start, k);
      t.min_on_pass = std::min(t.min_on_pass, run.speed);
      if (!t.slowdowns.empty() && run.from_waypoint <= t.slowdowns.back().to_waypoint) {
        // Runs a sample or two apart between the same waypoints are one slowdown, named by its slowest part.
        Slowdown& previous = t.slowdowns.back();
        previous.to_waypoint = std::max(previous.to_waypoint, run.to_waypoint);
        if (run.speed < previous.speed) previous.speed = run.speed, previous.limit = run.limit, previous.reason = run.reason;
        continue;
      }
      t.slowdowns.push_back(run);
    }
    if (!std::isfinite(t.min_on_pass)) t.min_on_pass = 0.0;
  }

  // Why the slow steps [start, end) are slow: the run meets the spray switching on (sample start - 2 is off) or
  // off (sample end is off) while the spot is still coming up to speed or slowing down, or neither.
  static const char* slowdown_reason(const Trajectory& t, const std::vector<char>& painted, Eigen::Index start,
                                     Eigen::Index end) {
    const Eigen::Index n = static_cast<Eigen::Index>(t.spray.size());
    if (end < n && !painted[end] && t.spray[end] == 0 && t.spot_speed[end - 1] < t.spot_speed[start])
      return kRunUpTooShortAtEnd;
    if (start >= 2 && !painted[start - 2] && t.spray[start - 2] == 0 && t.spot_speed[start] < t.spot_speed[end - 1])
      return kRunUpTooShortAtStart;
    return kJointLimitOnPass;
  }

  static int waypoint_before(const Trajectory& t, double time) {
    return std::min(waypoint_at(t.waypoint_time, time), std::max(0, static_cast<int>(t.waypoint_time.size()) - 2));
  }

  // The (quantity, joint) nearest its limit over samples [from, to].
  std::string most_used_limit(const Trajectory& t, Eigen::Index from, Eigen::Index to) const {
    double best = -1.0;
    std::string name;
    auto consider = [&](double use, const char* quantity, int j) {
      if (use > best) best = use, name = std::string(quantity) + " J" + std::to_string(j + 1);
    };
    for (Eigen::Index k = from; k <= to; ++k)
      for (int j = 0; j < robot_.dof(); ++j) {
        consider(std::abs(t.dq(k, j)) / limits_.velocity[j], "velocity", j);
        consider(std::abs(t.ddq(k, j)) / limits_.acceleration[j], "acceleration", j);
        consider(std::abs(t.jerk(k, j)) / limits_.jerk[j], "jerk", j);
      }
    return name;
  }

  const RobotModel& robot_;
  const JointLimits& limits_;
  TimingOptions options_;
  SpotFunction spot_, standoff_;
  Knots knots_;
  std::vector<double> shares_;  // each knot's blend share (kBlendShare, narrowed where samples broke alpha)
  detail::JointCurve curve_;
  double width_;
  std::vector<double> grid_, spot_rate_;
  std::vector<double> sample_s_;  // path parameter of the last sampled trajectory's samples
  std::vector<detail::CurvePoint> points_;
  std::vector<char> capped_;
};

}  // namespace

int waypoint_at(const std::vector<double>& waypoint_time, double time) {
  const auto it = std::upper_bound(waypoint_time.begin(), waypoint_time.end(), time);
  return std::max(0, static_cast<int>(it - waypoint_time.begin()) - 1);
}

Eigen::VectorXd narrowed_curve_deviation(const RobotModel& robot, const TimingOptions& options, double max_joint_step) {
  const double narrowed = 2 * (max_joint_step / 3) * kLeastShare / detail::kBlendShare;
  const Eigen::VectorXd& a = robot.limits().acceleration;
  Eigen::VectorXd out(robot.dof());
  for (int i = 0; i < robot.dof(); ++i)
    out[i] = narrowed + (std::isfinite(a[i]) ? 2 * options.sample_period * options.sample_period / 8 * a[i] : 0.0);
  return out;
}

Trajectory time_trajectory(const RobotModel& robot, const std::vector<Eigen::VectorXd>& joints,
                           const std::vector<int>& spray, const TimingOptions& options, const SpotFunction& spot) {
  validate(robot, joints, spray, options);
  return Timer(robot, joints, spray, options, spot).run();
}

std::vector<char> painted_samples(const Trajectory& t) {
  std::vector<char> out(t.time.size(), 0);
  for (size_t k = 0; k < out.size(); ++k) out[k] = t.spray[k] != 0 && std::isfinite(t.offset[k]);
  return out;
}

std::vector<size_t> violating_samples(const Trajectory& t, double offset, double tolerance, double max_angle) {
  std::vector<size_t> out;
  const std::vector<char> painted = painted_samples(t);
  for (size_t k = 0; k < t.time.size(); ++k)
    if (painted[k] && !violation(t, k, offset, tolerance, max_angle).empty()) out.push_back(k);
  return out;
}

std::string describe_violations(const Trajectory& t, const std::vector<size_t>& bad, double offset, double tolerance,
                                double max_angle) {
  if (bad.empty()) return {};
  const size_t k = bad.front();
  const int before = waypoint_at(t.waypoint_time, t.time[k]);
  const int after = std::min(before + 1, static_cast<int>(t.waypoint_time.size()) - 1);
  return format("at t = %.3f s", t.time[k]) + " (waypoints " + std::to_string(before) + "-" + std::to_string(after) +
         ") " + violation(t, k, offset, tolerance, max_angle) + " (" + std::to_string(bad.size()) + " of " +
         std::to_string(t.time.size()) + " samples violate)";
}

std::string check_samples(const Trajectory& t, double offset, double tolerance, double max_angle) {
  return describe_violations(t, violating_samples(t, offset, tolerance, max_angle), offset, tolerance, max_angle);
}

}  // namespace freecover
