#include "freecover/coat/coat_simulator.hpp"
#include "geometry/angle.hpp"

#include "freecover/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace freecover {

namespace {

using detail::kPi;
// Gaussian: r = width / 2 holds kGaussianWidthShare of the flux, 1 - exp(-r^2 / 2 sigma^2) = share.
const double kGaussianWidthSigmas = std::sqrt(-2.0 * std::log(1.0 - kGaussianWidthShare));
// The Gaussian is cut where it falls below 1e-3 of its peak (99.9 % of the flux inside).
const double kGaussianCutoffSigmas = std::sqrt(2.0 * std::log(1000.0));

// A derived spacing must stay flat for spacings this much (relative) wider or narrower: the footprint
// grows and shrinks by about that much with the standoff within its tolerance and a tilt within alpha.
constexpr double kSpacingTolerance = 0.05;

double gaussian_sigma(const SprayOptions& s) { return s.width / (2.0 * kGaussianWidthSigmas); }

std::string problem(const std::string& field, const std::string& rule, double value) {
  std::ostringstream out;
  out << "spray." << field << " must be " << rule << ", got " << value;
  return out.str();
}

/// Cross-profile (marginal of f across the narrower footprint axis), unnormalised, x in m.
double cross_profile(const SprayOptions& s, double x) {
  const double narrow = std::min(1.0, s.aspect);
  if (s.profile == SprayProfile::Gaussian) {
    const double sigma = gaussian_sigma(s) * narrow;
    return std::exp(-0.5 * x * x / (sigma * sigma));
  }
  const double r = 0.5 * s.width * narrow;
  const double t = 1.0 - x * x / (r * r);
  return t > 0 ? std::pow(t, s.beta - 0.5) : 0.0;  // the projection of (1 - r^2/R^2)^(beta-1) along a line
}

}  // namespace

SprayProfile spray_profile_from_string(const std::string& name) {
  if (name == "gaussian") return SprayProfile::Gaussian;
  if (name == "beta") return SprayProfile::Beta;
  throw InvalidInputError("spray.profile must be one of gaussian, beta; got '" + name + "'");
}

const char* to_string(SprayProfile profile) {
  return profile == SprayProfile::Beta ? "beta" : "gaussian";
}

std::vector<std::string> SprayOptions::validate() const {
  std::vector<std::string> problems;
  if (!(std::isfinite(width) && width > 0)) problems.push_back(problem("width", "> 0 m", width));
  if (!(std::isfinite(aspect) && aspect > 0)) problems.push_back(problem("aspect", "> 0", aspect));
  if (!(std::isfinite(beta) && beta >= 1)) problems.push_back(problem("beta", ">= 1", beta));
  if (!(std::isfinite(flow) && flow >= 0)) problems.push_back(problem("flow", ">= 0 micrometres m^2/s", flow));
  if (!std::isfinite(overshoot)) problems.push_back(problem("overshoot", "finite (< 0 = auto)", overshoot));
  return problems;
}

double plane_rate(const SprayOptions& s, double x, double y) {
  if (s.profile == SprayProfile::Gaussian) {
    const double sx = gaussian_sigma(s), sy = sx * s.aspect;
    const double q = x * x / (sx * sx) + y * y / (sy * sy);
    if (q > kGaussianCutoffSigmas * kGaussianCutoffSigmas) return 0.0;
    return s.flow / (2.0 * kPi * sx * sy) * std::exp(-0.5 * q);
  }
  const double rx = 0.5 * s.width, ry = rx * s.aspect;
  const double t = 1.0 - x * x / (rx * rx) - y * y / (ry * ry);
  if (t <= 0) return 0.0;
  return s.flow * s.beta / (kPi * rx * ry) * std::pow(t, s.beta - 1.0);
}

double footprint_cutoff(const SprayOptions& s) {
  const double wide = std::max(1.0, s.aspect);
  if (s.profile == SprayProfile::Gaussian) return kGaussianCutoffSigmas * gaussian_sigma(s) * wide;
  return 0.5 * s.width * wide;
}

double deposition_rate(const SprayOptions& s, double standoff, const Eigen::Isometry3d& tcp,
                       const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const Eigen::Vector3d d = point - tcp.translation();
  const Eigen::Matrix3d r = tcp.linear();
  const double z = d.dot(r.col(2));
  if (z <= 0) return 0.0;
  const double l = d.norm();
  const double cos_gamma = -d.dot(normal) / l;
  if (cos_gamma <= 0) return 0.0;
  const double scale = standoff / z;  // the ray crosses the standoff plane at (x, y) * h / z
  const double f = plane_rate(s, d.dot(r.col(0)) * scale, d.dot(r.col(1)) * scale);
  if (f == 0.0) return 0.0;
  // (l_p / l_s)^2 = (h / z)^2, cos(theta) = z / l.
  return f * scale * scale * cos_gamma * l / z;
}

namespace {

// Integral of the cross-profile over the line, for the ripple's mean.
double cross_profile_integral(const SprayOptions& s) {
  constexpr int kQuadrature = 2000;
  const double reach = footprint_cutoff(s) / std::max(1.0, s.aspect) * std::min(1.0, s.aspect);
  double integral = 0;
  const double h = 2.0 * reach / kQuadrature;
  for (int i = 0; i <= kQuadrature; ++i) {
    const double w = (i == 0 || i == kQuadrature) ? 0.5 : 1.0;
    integral += w * cross_profile(s, -reach + i * h) * h;
  }
  return integral;
}

// (max - min) / (2 mean) of the summed cross-profiles `spacing` apart, the profile's integral given.
double ripple_of(const SprayOptions& s, double spacing, double integral) {
  constexpr int kSamples = 64;  // across one period
  const double reach = footprint_cutoff(s) / std::max(1.0, s.aspect) * std::min(1.0, s.aspect);
  const int passes = static_cast<int>(std::ceil(reach / spacing)) + 1;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (int i = 0; i < kSamples; ++i) {
    const double x = spacing * i / kSamples;
    double sum = 0;
    for (int k = -passes; k <= passes; ++k) sum += cross_profile(s, x + k * spacing);
    lo = std::min(lo, sum);
    hi = std::max(hi, sum);
  }
  return (hi - lo) / (2.0 * integral / spacing);
}

}  // namespace

double predicted_ripple(const SprayOptions& s, double spacing) {
  if (!(spacing > 0)) throw InvalidInputError("predicted_ripple: spacing must be > 0 m");
  return ripple_of(s, spacing, cross_profile_integral(s));
}

double flat_coat_spacing(const SprayOptions& s, double ripple, double pitch) {
  if (!(ripple > 0)) throw InvalidInputError("flat_coat_spacing: ripple must be > 0");
  if (!(std::isfinite(pitch) && pitch >= 0)) throw InvalidInputError("flat_coat_spacing: pitch must be >= 0 m");
  // The ripple on a fine ladder of spacings up to two widths (and the tolerance beyond), once.
  const double step = s.width / 1000.0, integral = cross_profile_integral(s);
  const double widest = 2.0 * s.width;
  std::vector<double> ladder;  // ladder[i]: the ripple at (i + 1) * step
  for (int i = 0; i * step <= widest * (1 + kSpacingTolerance); ++i) ladder.push_back(ripple_of(s, (i + 1) * step, integral));
  // A spacing qualifies when every spacing within the tolerance of it keeps the ripple within bounds.
  const auto flat = [&](double spacing) {
    if (ripple_of(s, spacing, integral) > ripple) return false;
    const int lo = static_cast<int>(std::ceil(spacing * (1 - kSpacingTolerance) / step)) - 1;
    const int hi = static_cast<int>(std::floor(spacing * (1 + kSpacingTolerance) / step)) - 1;
    for (int i = std::max(lo, 0); i <= std::min(hi, static_cast<int>(ladder.size()) - 1); ++i)
      if (ladder[i] > ripple) return false;
    return true;
  };
  const double unit = pitch > 0 ? pitch : step;
  double best = 0.0;
  for (int k = 1; k * unit <= widest + 1e-12; ++k)  // all of them: a beta profile's ripple is not monotone
    if (flat(k * unit)) best = k * unit;
  return best > 0 ? best : unit;
}

}  // namespace freecover
