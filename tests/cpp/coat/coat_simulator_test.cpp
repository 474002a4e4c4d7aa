// Analytic checks of the spray model and the coat simulation on a flat plate.
#include "freecover/coat/coat_simulator.hpp"
#include "geometry/angle.hpp"

#include "freecover/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace freecover {
namespace {

using freecover::detail::kPi;
constexpr double kStandoff = 0.10;

/// A plate in z = 0, x in [-a, a], y in [-b, b], vertices `step` apart, normals +z.
struct Plate {
  Vertices v;
  Faces f;
  int nx = 0, ny = 0;
  double a = 0, b = 0, step = 0;
  Plate(double a_, double b_, double step_) : a(a_), b(b_), step(step_) {
    nx = static_cast<int>(std::round(2 * a / step)) + 1;
    ny = static_cast<int>(std::round(2 * b / step)) + 1;
    v.resize(nx * ny, 3);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) v.row(j * nx + i) << -a + i * step, -b + j * step, 0.0;
    f.resize(2 * (nx - 1) * (ny - 1), 3);
    int n = 0;
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        const int p = j * nx + i;
        f.row(n++) << p, p + 1, p + nx + 1;
        f.row(n++) << p, p + nx + 1, p + nx;
      }
  }
  int at(int i, int j) const { return j * nx + i; }
  /// The i index of x (vertices lie on the step grid).
  int column(double x) const { return static_cast<int>(std::round((x + a) / step)); }
};

/// A gun at `position` spraying along `axis` (TCP z), TCP x along world x where possible.
Eigen::Isometry3d gun(const Eigen::Vector3d& position, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d z = axis.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << x, z.cross(x), z;
  t.translation() = position;
  return t;
}

/// Samples of a straight pass at height h along y = y0 from x0 to x1 at `speed`, period dt.
void add_pass(std::vector<Eigen::Isometry3d>& poses, std::vector<double>& time, double y0, double x0, double x1,
              double h, double speed, double dt) {
  const int n = static_cast<int>(std::round(std::abs(x1 - x0) / (speed * dt)));
  const double t0 = time.empty() ? 0.0 : time.back() + dt;
  for (int i = 0; i <= n; ++i) {
    poses.push_back(gun({x0 + (x1 - x0) * i / n, y0, h}, -Eigen::Vector3d::UnitZ()));
    time.push_back(t0 + i * dt);
  }
}

/// Total paint on the plate, micrometres * m^2 (trapezoid over the vertex grid).
double volume(const Plate& p, const Eigen::VectorXd& t) {
  double sum = 0;
  for (int j = 0; j < p.ny; ++j)
    for (int i = 0; i < p.nx; ++i) {
      const double w = (i == 0 || i == p.nx - 1 ? 0.5 : 1.0) * (j == 0 || j == p.ny - 1 ? 0.5 : 1.0);
      sum += w * t[p.at(i, j)];
    }
  return sum * p.step * p.step;
}

TEST(SprayModel, PlaneProfileIntegratesToTheFlow) {
  for (const SprayProfile profile : {SprayProfile::Gaussian, SprayProfile::Beta}) {
    SprayOptions s;
    s.profile = profile;
    s.flow = 3.0;
    s.aspect = 0.6;
    const double r = footprint_cutoff(s), h = r / 400;
    double sum = 0;
    for (double x = -r; x <= r; x += h)
      for (double y = -r; y <= r; y += h) sum += plane_rate(s, x, y) * h * h;
    EXPECT_NEAR(sum, 3.0, 3.0 * (profile == SprayProfile::Gaussian ? 2e-3 : 5e-3)) << to_string(profile);
  }
}

TEST(SprayModel, GaussianWidthHoldsTheStatedShare) {
  SprayOptions s;  // circular Gaussian
  const double r = s.width / 2, h = r / 300;
  double inside = 0;
  for (double x = -r; x <= r; x += h)
    for (double y = -r; y <= r; y += h)
      if (x * x + y * y <= r * r) inside += plane_rate(s, x, y) * h * h;
  EXPECT_NEAR(inside, kGaussianWidthShare * s.flow, 5e-3);
}

TEST(SprayModel, FartherGunSpreadsTheSamePaintByTheInverseSquare) {
  SprayOptions s;
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  const double near = deposition_rate(s, kStandoff, gun({0, 0, kStandoff}, -n), {0, 0, 0}, n);
  const double far = deposition_rate(s, kStandoff, gun({0, 0, 1.5 * kStandoff}, -n), {0, 0, 0}, n);
  EXPECT_NEAR(near, plane_rate(s, 0, 0), 1e-9 * near);
  EXPECT_NEAR(far / near, 1.0 / (1.5 * 1.5), 1e-9);
  // Off the axis the farther gun's spot is wider: at the plane's 1-sigma point it lays more than (1/1.5)^2 as much.
  const Eigen::Vector3d side(0.02, 0, 0);
  EXPECT_GT(deposition_rate(s, kStandoff, gun({0, 0, 1.5 * kStandoff}, -n), side, n),
            deposition_rate(s, kStandoff, gun({0, 0, kStandoff}, -n), side, n) / (1.5 * 1.5));
}

TEST(SprayModel, TiltedGunLaysCosineOfTheIncidence) {
  SprayOptions s;
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  for (const double deg : {10.0, 30.0, 60.0}) {
    const double phi = deg * kPi / 180;
    const Eigen::Vector3d axis(std::sin(phi), 0, -std::cos(phi));
    const double rate = deposition_rate(s, kStandoff, gun(-kStandoff * axis, axis), {0, 0, 0}, n);
    EXPECT_NEAR(rate, plane_rate(s, 0, 0) * std::cos(phi), 1e-9 * rate) << deg;
  }
  // A face turned away, and a point behind the gun, get nothing.
  EXPECT_EQ(deposition_rate(s, kStandoff, gun({0, 0, kStandoff}, -n), {0, 0, 0}, -n), 0.0);
  EXPECT_EQ(deposition_rate(s, kStandoff, gun({0, 0, kStandoff}, n), {0, 0, 0}, n), 0.0);
}

TEST(SprayModel, GaussianRippleMatchesThePoissonSum) {
  // Summed Gaussians of sigma, spacing s: ripple = 2 exp(-2 pi^2 sigma^2 / s^2) to first order.
  SprayOptions s;
  const double sigma = s.width / (2 * std::sqrt(-2 * std::log(1 - kGaussianWidthShare)));
  for (const double spacing : {0.02, 0.025, 0.03, 0.035}) {
    const double expected = 2 * std::exp(-2 * kPi * kPi * sigma * sigma / (spacing * spacing));
    EXPECT_NEAR(predicted_ripple(s, spacing), expected, 0.03 * expected + 1e-4) << spacing;
  }
  // The widest spacing flat to +-2 % also 5 % off it (the Gaussian's ripple grows with the spacing).
  const double flat = flat_coat_spacing(s, 0.02);
  for (const double f : {0.95, 1.0, 1.05}) EXPECT_LE(predicted_ripple(s, flat * f), 0.02) << f;
  EXPECT_GT(predicted_ripple(s, (flat + s.width / 500) * 1.05), 0.02);
  // On 1 cm rows: the widest whole number of rows that is flat.
  const double rows = flat_coat_spacing(s, 0.02, 0.01);
  EXPECT_NEAR(rows, 0.01 * std::floor(flat / 0.01 + 1e-9), 1e-12);
}

// Whether `spacing` and every multiple of width / 1000 within +-5 % of it keep the predicted ripple within
// `ripple` (brute force, one predicted_ripple each).
bool flat_within_tolerance(const SprayOptions& s, double spacing, double ripple) {
  const double step = s.width / 1000;
  if (predicted_ripple(s, spacing) > ripple) return false;
  for (int k = static_cast<int>(std::ceil(spacing * 0.95 / step)); k <= static_cast<int>(std::floor(spacing * 1.05 / step)); ++k)
    if (predicted_ripple(s, k * step) > ripple) return false;
  return true;
}

TEST(SprayModel, DerivedSpacingIsTheWidestFlatOneForEveryProfile) {
  // A beta profile's ripple is not monotone in the spacing (it rises, falls and rises again): every
  // spacing up to two widths is a candidate, and the widest flat one (also 5 % off it) is taken.
  for (const double beta : {0.0, 2.0, 3.0, 5.0}) {  // 0: Gaussian
    SprayOptions s;
    s.profile = beta > 0 ? SprayProfile::Beta : SprayProfile::Gaussian;
    s.beta = std::max(beta, 1.0);
    for (const double pitch : {0.0, 0.005, 0.01}) {
      SCOPED_TRACE("beta " + std::to_string(beta) + ", pitch " + std::to_string(pitch));
      const double flat = flat_coat_spacing(s, 0.02, pitch);
      if (pitch > 0) EXPECT_NEAR(flat / pitch, std::round(flat / pitch), 1e-9);
      EXPECT_TRUE(flat_within_tolerance(s, flat, 0.02));
      const double unit = pitch > 0 ? pitch : s.width / 100;
      for (double wider = (std::floor(flat / unit + 1e-9) + 1) * unit; wider <= 2 * s.width; wider += unit)
        EXPECT_FALSE(flat_within_tolerance(s, wider, 0.02)) << wider;
    }
  }
}

TEST(SprayModel, BadOptionsNameTheirField) {
  SprayOptions s;
  s.width = 0;
  s.beta = 0.5;
  const auto problems = s.validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("spray.width"), std::string::npos);
  EXPECT_NE(problems[1].find("spray.beta"), std::string::npos);
  EXPECT_THROW(spray_profile_from_string("cone"), InvalidInputError);
  const Plate plate(0.05, 0.05, 0.01);
  const MeshIndex mesh(plate.v, plate.f);
  EXPECT_THROW(CoatSimulator(mesh, 1, s, kStandoff), InvalidInputError);
}

class PlateCoat : public ::testing::TestWithParam<SprayProfile> {};

TEST_P(PlateCoat, StraightPassCrossProfileIntegratesToFlowTimesTime) {
  const Plate plate(0.15, 0.10, 0.0025);
  const MeshIndex mesh(plate.v, plate.f);
  SprayOptions s;
  s.profile = GetParam();
  s.flow = 2.0;
  const double speed = 0.1, dt = 0.01;
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> time;
  add_pass(poses, time, 0.0, -0.08, 0.08, kStandoff, speed, dt);
  const Eigen::VectorXd t = CoatSimulator(mesh, 1, s, kStandoff).simulate(poses, time);
  // All the flux lands on the plate: volume = flow * spray time.
  EXPECT_NEAR(volume(plate, t), s.flow * time.back(), 0.01 * s.flow * time.back());
  // Across the middle of the pass: integral over y = flow / speed (micrometres * m).
  double cross = 0;
  const int i = plate.column(0.0);
  for (int j = 0; j < plate.ny; ++j) cross += t[plate.at(i, j)] * plate.step;
  EXPECT_NEAR(cross, s.flow / speed, 0.01 * s.flow / speed);
  // Nothing beyond the footprint.
  EXPECT_EQ(t[plate.at(i, 0)], 0.0);
}

TEST_P(PlateCoat, PassesAtTheDerivedSpacingLayAFlatCoat) {
  const Plate plate(0.15, 0.15, 0.0025);
  const MeshIndex mesh(plate.v, plate.f);
  SprayOptions s;
  s.profile = GetParam();
  const double spacing = flat_coat_spacing(s, 0.02), speed = 0.1, dt = 0.005;
  const auto coat = [&](double pitch) {
    std::vector<Eigen::Isometry3d> poses;
    std::vector<double> time;
    for (int k = -4; k <= 4; ++k) add_pass(poses, time, k * pitch, -0.12, 0.12, kStandoff, speed, dt);
    const Eigen::VectorXd t = CoatSimulator(mesh, 1, s, kStandoff).simulate(poses, time);
    // Ripple across the middle passes, at x = 0.
    double lo = 1e300, hi = 0, sum = 0;
    int n = 0;
    for (int j = 0; j < plate.ny; ++j) {
      const double y = -plate.b + j * plate.step;
      if (std::abs(y) > pitch) continue;
      const double value = t[plate.at(plate.column(0.0), j)];
      lo = std::min(lo, value);
      hi = std::max(hi, value);
      sum += value;
      ++n;
    }
    const double mean = sum / n;
    EXPECT_NEAR(mean, s.flow / (speed * pitch), 0.02 * mean);
    return (hi - lo) / (2 * mean);
  };
  // +-2 % by design; the simulation samples the passes every 0.5 mm and the plate every 2.5 mm.
  EXPECT_LE(coat(spacing), 0.025) << spacing;
  // At a spacing of one spray width the same passes leave stripes, as predicted.
  EXPECT_GT(coat(s.width), 0.10);
  EXPECT_GT(predicted_ripple(s, s.width), 0.10);
}

TEST_P(PlateCoat, SprayMaskOffLaysNothingAndTheFarSideStaysBare) {
  const Plate plate(0.1, 0.1, 0.005);
  const MeshIndex mesh(plate.v, plate.f);
  SprayOptions s;
  s.profile = GetParam();
  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> time;
  add_pass(poses, time, 0.0, -0.05, 0.05, kStandoff, 0.1, 0.01);
  const CoatSimulator sim(mesh, 1, s, kStandoff);
  EXPECT_EQ(sim.simulate(poses, time, std::vector<int>(time.size(), 0)).maxCoeff(), 0.0);
  EXPECT_GT(sim.simulate(poses, time).maxCoeff(), 0.0);
  EXPECT_EQ(CoatSimulator(mesh, -1, s, kStandoff).simulate(poses, time).maxCoeff(), 0.0);
  EXPECT_THROW(sim.simulate(poses, time, {1, 0}), InvalidInputError);
}

INSTANTIATE_TEST_SUITE_P(Profiles, PlateCoat, ::testing::Values(SprayProfile::Gaussian, SprayProfile::Beta),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// The band test against every edge, the plain way: the binned one must give exactly this.
std::vector<char> inside_band_brute_force(const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& uv,
                                          const std::vector<std::vector<Eigen::Vector2d>>& boundary, double band) {
  std::vector<char> inside(static_cast<size_t>(uv.rows()), 0);
  for (Eigen::Index i = 0; i < uv.rows(); ++i) {
    const Eigen::Vector2d p = uv.row(i).transpose();
    if (!p.allFinite()) continue;
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& polygon : boundary)
      for (size_t e = 0; e < polygon.size(); ++e) {
        const Eigen::Vector2d a = polygon[e], ab = polygon[(e + 1) % polygon.size()] - a;
        const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
        nearest = std::min(nearest, (a + t * ab - p).squaredNorm());
      }
    inside[static_cast<size_t>(i)] = nearest >= band * band ? 1 : 0;
  }
  return inside;
}

TEST(CoatStatistics, BandOnRaggedBoundariesMatchesEveryEdgeChecked) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    // A star-shaped outer loop with 40-400 ragged edges around (0.3, 0.2), a hole, a one-point "loop".
    std::vector<std::vector<Eigen::Vector2d>> boundary(3);
    const int n = 40 + 18 * trial;
    for (int k = 0; k < n; ++k) {
      const double phi = 2 * kPi * k / n, r = 0.15 + 0.1 * unit(rng);
      boundary[0].push_back({0.3 + r * std::cos(phi), 0.2 + 0.7 * r * std::sin(phi)});
    }
    for (int k = 0; k < 6; ++k) boundary[1].push_back({0.3 + 0.03 * std::cos(k), 0.2 + 0.03 * std::sin(k)});
    boundary[2].push_back({0.3 + 0.2 * unit(rng), 0.2});
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(3000, 2);
    for (Eigen::Index i = 0; i < uv.rows(); ++i) uv.row(i) << 0.6 * unit(rng), 0.45 * unit(rng) - 0.02;
    // Points on the band's edge itself, where the binning must not round an edge away.
    const double band = 0.005 + 0.02 * unit(rng);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d& a = boundary[0][static_cast<size_t>(i % n)];
      uv.row(i) = (a + Eigen::Vector2d(band, 0)).transpose();
    }
    uv(7, 0) = std::nan("");
    EXPECT_EQ(vertices_inside_band(uv, boundary, band), inside_band_brute_force(uv, boundary, band)) << "trial " << trial;
  }
  const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> one = Eigen::RowVector2d(0.1, 0.1);
  EXPECT_EQ(vertices_inside_band(one, {}, 0.01), std::vector<char>{1});  // no boundary: everything inside
}

TEST(CoatStatistics, BandAndAreaWeights) {
  const Plate plate(0.1, 0.1, 0.01);  // 21 x 21 vertices, uv = xy
  const MeshIndex mesh(plate.v, plate.f);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv = plate.v.leftCols<2>();
  const int unknown = plate.at(5, 10);  // (x, y) = (-0.05, 0): inside, but its uv is unknown
  uv(unknown, 0) = std::nan("");
  const std::vector<std::vector<Eigen::Vector2d>> boundary = {{{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}}};
  const std::vector<char> inside = vertices_inside_band(uv, boundary, 0.025);
  int count = 0;
  for (const char c : inside) count += c;
  EXPECT_EQ(count, 15 * 15 - 1);  // |x|, |y| <= 0.07, less the unknown one
  EXPECT_EQ(inside[unknown], 0);
  // Thickness 10 on the left half, 12 on the right (x > 0), 10.5 on the line x = 0.
  Eigen::VectorXd t(plate.v.rows());
  for (Eigen::Index i = 0; i < t.size(); ++i) t[i] = plate.v(i, 0) > 1e-9 ? 12.0 : (plate.v(i, 0) < -1e-9 ? 10.0 : 10.5);
  const CoatStats s = coat_statistics(mesh, t, inside);
  const double mean = (105 * 10.0 + 105 * 12.0 + 15 * 10.5 - 10.0) / 224;  // interior vertices: equal areas
  EXPECT_NEAR(s.mean_um, mean, 1e-9);
  EXPECT_EQ(s.min_um, 10.0);
  EXPECT_EQ(s.max_um, 12.0);
  EXPECT_NEAR(s.area_m2, 224 * 1e-4, 1e-12);
  EXPECT_NEAR(s.within_10pct, 1.0, 1e-12);  // every value within 10 % of ~10.97
  EXPECT_NEAR(s.cv, s.std_um / s.mean_um, 1e-12);
  t[plate.at(10, 10)] = 20.0;
  EXPECT_NEAR(coat_statistics(mesh, t, inside).within_10pct, 1.0 - 1.0 / 224, 1e-12);
}

}  // namespace
}  // namespace freecover
