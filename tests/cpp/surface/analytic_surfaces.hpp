#pragma once
// Analytic test surfaces for the uv map and the grid (reusable by other areas' tests): each comes
// as an irregular triangle mesh (a grid in its parameter domain whose interior vertices are jittered
// along the surface by a seeded generator), the analytic arc-length (u, v) of every vertex, the
// inverse map (u, v) -> point, and the S_f frame that INTERFACES.md prescribes.
#include <freecover/geometry/mesh.hpp>
#include "geometry/angle.hpp"
#include "surface/mesh_topology.hpp"
#include <freecover/surface/uv_map.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace freecover::testing {

using freecover::detail::kPi;

/// Arc length of a planar curve tabulated finely, with its inverse (linear interpolation).
class ArcTable {
 public:
  /// `speed(x)` = |dC/dx| on [x0, x1].
  ArcTable(const std::function<double(double)>& speed, double x0, double x1, int samples = 20000) {
    x_.resize(samples + 1);
    s_.resize(samples + 1);
    const double h = (x1 - x0) / samples;
    s_[0] = 0.0;
    for (int i = 0; i <= samples; ++i) x_[i] = x0 + i * h;
    for (int i = 1; i <= samples; ++i)  // Simpson on each sample interval
      s_[i] = s_[i - 1] + h / 6.0 * (speed(x_[i - 1]) + 4.0 * speed(x_[i - 1] + 0.5 * h) + speed(x_[i]));
  }
  double s_at(double x) const { return lookup(x_, s_, x); }
  double x_at(double s) const { return lookup(s_, x_, s); }
  double total() const { return s_.back(); }

 private:
  static double lookup(const std::vector<double>& from, const std::vector<double>& to, double q) {
    const auto it = std::upper_bound(from.begin(), from.end(), q);
    const std::size_t i = std::clamp<std::size_t>(it - from.begin(), 1, from.size() - 1);
    const double t = (q - from[i - 1]) / (from[i] - from[i - 1]);
    return to[i - 1] + t * (to[i] - to[i - 1]);
  }
  std::vector<double> x_, s_;
};

struct AnalyticSurface {
  std::string name;
  SurfaceType type = SurfaceType::SoT;
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();  ///< S_f in mesh coordinates
  Vertices vertices;
  Faces faces;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv;  ///< analytic (u, v) per vertex, m
  std::function<Eigen::Vector3d(double u, double v)> point_at;   ///< analytic inverse, mesh frame
};

/// Meshes p(s, t) over [0, 1]^2 with ns x nt cells; interior vertices move by up to `jitter` cells
/// in (s, t) (seeded), so the triangulation is irregular but every vertex lies on the surface.
/// With periodic_s the s = 1 column is the s = 0 column (a closed surface of rotation).
template <class Param>
void mesh_parameter_grid(AnalyticSurface& out, int ns, int nt, double jitter, unsigned seed, bool periodic_s,
                         Param&& surface_point /* (s, t) -> (point, (u, v)) */) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  const int columns = periodic_s ? ns : ns + 1;
  out.vertices.resize(columns * (nt + 1), 3);
  out.uv.resize(columns * (nt + 1), 2);
  const auto id = [&](int i, int k) { return (periodic_s ? i % ns : i) * (nt + 1) + k; };
  for (int i = 0; i < columns; ++i)
    for (int k = 0; k <= nt; ++k) {
      double s = double(i) / ns, t = double(k) / nt;
      const bool interior_s = periodic_s || (i > 0 && i < ns);
      if (interior_s && k > 0 && k < nt) {
        s += offset(rng) / ns;
        t += offset(rng) / nt;
      }
      const auto [p, uv] = surface_point(s, t);
      out.vertices.row(id(i, k)) = p.transpose();
      out.uv.row(id(i, k)) = uv.transpose();
    }
  out.faces.resize(2 * ns * nt, 3);
  int f = 0;
  for (int i = 0; i < ns; ++i)
    for (int k = 0; k < nt; ++k) {
      const int a = id(i, k), b = id(i + 1, k), c = id(i + 1, k + 1), d = id(i, k + 1);
      if ((i + k) % 2 == 0) {
        out.faces.row(f++) << a, b, c;
        out.faces.row(f++) << a, c, d;
      } else {
        out.faces.row(f++) << a, b, d;
        out.faces.row(f++) << b, c, d;
      }
    }
}

/// SoT: a wall y = A sin(2 pi x / lambda), x in [0, length], extruded along z to `height`.
/// `jitter` (cells) as in mesh_parameter_grid: 0 gives a regular triangulation.
inline AnalyticSurface extruded_sine(int ns = 60, int nt = 25, unsigned seed = 1, double jitter = 0.3) {
  const double length = 0.8, height = 0.5, amplitude = 0.04, k = 2.0 * kPi / 0.5;
  const auto arc = std::make_shared<ArcTable>(
      [=](double x) { return std::hypot(1.0, amplitude * k * std::cos(k * x)); }, 0.0, length);
  AnalyticSurface out;
  out.name = "extruded_sine";
  out.type = SurfaceType::SoT;
  mesh_parameter_grid(out, ns, nt, jitter, seed, false, [&](double s, double t) {
    const double x = s * length, z = t * height;
    return std::make_pair(Eigen::Vector3d(x, amplitude * std::sin(k * x), z), Eigen::Vector2d(z, arc->s_at(x)));
  });
  out.point_at = [=](double u, double v) {
    const double x = arc->x_at(v);
    return Eigen::Vector3d(x, amplitude * std::sin(k * x), u);
  };
  return out;
}

/// SoT: two flat walls meeting at a sharp 90 deg edge (a machined part's corner), extruded along z:
/// the profile runs 0.3 m along +x, then 0.3 m along +y; z in [0, 0.3]. With ns even a column of
/// vertices lies on the edge (jitter moves the others along the profile).
inline AnalyticSurface extruded_corner(int ns = 24, int nt = 12, unsigned seed = 6, double jitter = 0.3) {
  const double leg = 0.3, height = 0.3;
  const auto profile = [=](double v) {
    return v <= leg ? Eigen::Vector2d(v, 0.0) : Eigen::Vector2d(leg, v - leg);
  };
  AnalyticSurface out;
  out.name = "extruded_corner";
  out.type = SurfaceType::SoT;
  mesh_parameter_grid(out, ns, nt, jitter, seed, false, [&](double s, double t) {
    const bool edge_column = std::abs(s - 0.5) < 0.5 / ns;  // the crease stays sharp in the mesh
    const double v = 2 * leg * (edge_column ? 0.5 : s), z = t * height;
    const Eigen::Vector2d xy = profile(v);
    return std::make_pair(Eigen::Vector3d(xy.x(), xy.y(), z), Eigen::Vector2d(z, v));
  });
  out.point_at = [=](double u, double v) {
    const Eigen::Vector2d xy = profile(v);
    return Eigen::Vector3d(xy.x(), xy.y(), u);
  };
  return out;
}

/// SoR: a surface of rotation about z with the profile (r(tau), z(tau)), tau in [0, 1], over
/// phi in [0, phi_max] (full revolution when phi_max = 2 pi).
inline AnalyticSurface revolved(const std::string& name, std::function<double(double)> r,
                                std::function<double(double)> z, double phi_max, int ns, int nt, unsigned seed,
                                double jitter = 0.3) {
  const double h = 1e-6;
  const auto arc = std::make_shared<ArcTable>(
      [=](double tau) { return std::hypot(r(tau + h) - r(tau - h), z(tau + h) - z(tau - h)) / (2 * h); }, 0.0, 1.0);
  const bool full = phi_max >= 2.0 * kPi - 1e-12;
  AnalyticSurface out;
  out.name = name;
  out.type = SurfaceType::SoR;
  mesh_parameter_grid(out, ns, nt, jitter, seed, full, [&](double s, double t) {
    const double phi = s * phi_max;
    return std::make_pair(Eigen::Vector3d(r(t) * std::cos(phi), r(t) * std::sin(phi), z(t)),
                          Eigen::Vector2d(r(t) * phi, arc->s_at(t)));
  });
  out.point_at = [=](double u, double v) {
    const double tau = arc->x_at(v), radius = r(tau), phi = u / radius;
    return Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), z(tau));
  };
  return out;
}

inline AnalyticSurface cylinder(double phi_max = kPi, int ns = 48, int nt = 20, unsigned seed = 2) {
  return revolved("cylinder", [](double) { return 0.2; }, [](double t) { return 0.4 * t; }, phi_max, ns, nt, seed);
}

/// A truncated cone, radius 0.25 m at z = 0 narrowing to 0.1 m at z = 0.4 m.
inline AnalyticSurface cone(double phi_max = kPi / 2, int ns = 40, int nt = 24, unsigned seed = 3) {
  return revolved("cone", [](double t) { return 0.25 - 0.15 * t; }, [](double t) { return 0.4 * t; }, phi_max, ns,
                  nt, seed);
}

/// A bell: the profile bulges and narrows (r between about 0.12 and 0.2 m) over 0.45 m of height.
inline AnalyticSurface bell(double phi_max = kPi / 2, int ns = 40, int nt = 40, unsigned seed = 4,
                            double jitter = 0.3) {
  return revolved("bell", [](double t) { return 0.16 + 0.04 * std::sin(1.5 * kPi * t); },
                  [](double t) { return 0.45 * t; }, phi_max, ns, nt, seed, jitter);
}

/// SoR: the bell's half turn cut obliquely at its foot: the profile starts at tau_0(phi) = 0.05 + 0.15
/// (1 - cos phi) / 2, from 22 mm up to 90 mm high, so the start boundary is no level circle and one v
/// (arc length from the start) means a different point of the profile in every section.
inline AnalyticSurface oblique_bell(int ns, int nt, unsigned seed, double jitter) {
  const auto r = [](double t) { return 0.16 + 0.04 * std::sin(1.5 * kPi * t); };
  const auto z = [](double t) { return 0.45 * t; };
  const auto start = [](double phi) { return 0.05 + 0.075 * (1.0 - std::cos(phi)); };
  const double h = 1e-6;
  const auto arc = std::make_shared<ArcTable>(
      [=](double t) { return std::hypot(r(t + h) - r(t - h), z(t + h) - z(t - h)) / (2 * h); }, 0.0, 1.0);
  AnalyticSurface out;
  out.name = "oblique_bell";
  out.type = SurfaceType::SoR;
  mesh_parameter_grid(out, ns, nt, jitter, seed, false, [&](double s, double t) {
    const double phi = s * kPi, tau = start(phi) + t * (1.0 - start(phi));
    return std::make_pair(Eigen::Vector3d(r(tau) * std::cos(phi), r(tau) * std::sin(phi), z(tau)),
                          Eigen::Vector2d(r(tau) * phi, arc->s_at(tau) - arc->s_at(start(phi))));
  });
  out.point_at = [=](double u, double v) {  // phi = u / r(tau(v, phi)): a contraction, iterated
    double phi = u / r(0.5), tau = 0.5;
    for (int i = 0; i < 20; ++i) {
      tau = arc->x_at(v + arc->s_at(start(phi)));
      phi = u / r(tau);
    }
    return Eigen::Vector3d(r(tau) * std::cos(phi), r(tau) * std::sin(phi), z(tau));
  };
  return out;
}

/// SoTR: an L-shaped wall. Its foot U runs from the origin along +y for 0.4 m, turns toward -x
/// round a corner of radius 0.15 m, then runs 0.4 m along -x. The wall leans outward with height:
/// offset w(z) = foot_slope z + 0.3 z^2 from U along U's outer normal, up to z = 0.4 m (with a
/// foot_slope the wall leans already at its foot, where U's plane meets it: its normal there leaves
/// that plane).
inline AnalyticSurface l_wall(int ns = 90, int nt = 20, unsigned seed = 5, double jitter = 0.3,
                              double foot_slope = 0.0) {
  const double leg1 = 0.4, radius = 0.15, leg2 = 0.4, height = 0.4, c = 0.3;
  const double corner = radius * kPi / 2, total = leg1 + corner + leg2;
  const auto lean = [=](double z) { return foot_slope * z + c * z * z; };
  const auto profile =
      std::make_shared<ArcTable>([=](double z) { return std::hypot(1.0, foot_slope + 2 * c * z); }, 0.0, height);
  // Centre line G(sigma) and outer normal N(sigma) at arc length sigma along U.
  const auto centre = [=](double sigma, Eigen::Vector2d& normal) -> Eigen::Vector2d {
    if (sigma <= leg1) {
      normal = {1, 0};
      return {0, sigma};
    }
    if (sigma <= leg1 + corner) {
      const double theta = (sigma - leg1) / radius;
      normal = {std::cos(theta), std::sin(theta)};
      return Eigen::Vector2d(-radius, leg1) + radius * normal;
    }
    normal = {0, 1};
    return {-radius - (sigma - leg1 - corner), leg1 + radius};
  };
  // u along the level z: the corner is run at radius (radius + w).
  const auto u_of = [=](double sigma, double w) {
    if (sigma <= leg1) return sigma;
    if (sigma <= leg1 + corner) return leg1 + (radius + w) * (sigma - leg1) / radius;
    return leg1 + (radius + w) * kPi / 2 + (sigma - leg1 - corner);
  };
  const auto sigma_of = [=](double u, double w) {
    if (u <= leg1) return u;
    if (u <= leg1 + (radius + w) * kPi / 2) return leg1 + radius * (u - leg1) / (radius + w);
    return leg1 + corner + (u - leg1 - (radius + w) * kPi / 2);
  };
  AnalyticSurface out;
  out.name = "l_wall";
  out.type = SurfaceType::SoTR;
  mesh_parameter_grid(out, ns, nt, jitter, seed, false, [&](double s, double t) {
    const double sigma = s * total, z = t * height, w = lean(z);
    Eigen::Vector2d n;
    const Eigen::Vector2d g = centre(sigma, n) + w * n;
    return std::make_pair(Eigen::Vector3d(g.x(), g.y(), z), Eigen::Vector2d(u_of(sigma, w), profile->s_at(z)));
  });
  out.point_at = [=](double u, double v) {
    const double z = profile->x_at(v), w = lean(z);
    Eigen::Vector2d n;
    const Eigen::Vector2d g = centre(sigma_of(u, w), n) + w * n;
    return Eigen::Vector3d(g.x(), g.y(), z);
  };
  return out;
}

/// SoT: a flat wall x = 0, y in [0, 0.4], z in [0, 0.3], on a regular 5 cm grid (no jitter) with a
/// hole of y in [0.15, 0.25], z in [0.10, 0.15]; uv = (z, y). Every section through a vertex runs
/// along grid edges, so none is cut short by the hole.
inline AnalyticSurface plate_with_hole() {
  AnalyticSurface plate;
  plate.name = "plate_with_hole";
  plate.type = SurfaceType::SoT;
  const int ns = 8, nt = 6;
  mesh_parameter_grid(plate, ns, nt, 0.0, 1, false, [](double s, double t) {
    const Eigen::Vector3d p(0.0, 0.4 * s, 0.3 * t);
    return std::make_pair(p, Eigen::Vector2d(p.z(), p.y()));
  });
  AnalyticSurface out = plate;
  out.faces.resize(plate.faces.rows() - 4, 3);
  int kept = 0;
  for (int i = 0; i < ns; ++i)
    for (int k = 0; k < nt; ++k)
      if (!((i == 3 || i == 4) && k == 2))
        for (int half = 0; half < 2; ++half) out.faces.row(kept++) = plate.faces.row(2 * (i * nt + k) + half);
  out.point_at = [](double u, double v) { return Eigen::Vector3d(0.0, v, u); };
  return out;
}

/// The same surface with every vertex moved along the surface's true normal (from `point_at` at the
/// vertex's analytic uv) by a Gaussian of standard deviation `sigma` (m, seeded): the noise of a
/// structured-light scan. `uv` and `point_at` stay those of the clean surface.
inline AnalyticSurface with_normal_noise(AnalyticSurface s, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  const double h = 1e-5;
  for (Eigen::Index v = 0; v < s.vertices.rows(); ++v) {
    const double u = s.uv(v, 0), w = s.uv(v, 1);
    const Eigen::Vector3d du = s.point_at(u + h, w) - s.point_at(u - h, w);
    const Eigen::Vector3d dv = s.point_at(u, w + h) - s.point_at(u, w - h);
    s.vertices.row(v) += noise(rng) * du.cross(dv).normalized().transpose();
  }
  s.name += "+noise";
  return s;
}

/// The same surface with every vertex moved along the mesh's own area-weighted vertex normal by a
/// Gaussian of standard deviation `sigma` (m, seeded), as tests/corpus/shapes.py does: a scan's noise
/// runs along its view rays, not the true normal, and the vertex normal of an irregular triangulation
/// is off the true one by a few degrees, so it takes a boundary off a plane it lies in (the start
/// edge on C_0's) even where the true normal lies in that plane. `uv` and `point_at` stay the clean ones.
inline AnalyticSurface with_mesh_normal_noise(AnalyticSurface s, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  const surface_detail::MeshTopology topology(s.vertices, s.faces);
  for (int v = 0; v < static_cast<int>(s.vertices.rows()); ++v)
    s.vertices.row(v) += noise(rng) * topology.vertex_normal(v).transpose();
  s.name += "+noise";
  return s;
}

/// The same surface moved rigidly by `motion`: vertices, frame and inverse map together.
inline AnalyticSurface moved(AnalyticSurface s, const Eigen::Isometry3d& motion) {
  for (Eigen::Index v = 0; v < s.vertices.rows(); ++v)
    s.vertices.row(v) = (motion * Eigen::Vector3d(s.vertices.row(v))).transpose();
  s.frame = motion * s.frame;
  const auto inner = s.point_at;
  s.point_at = [=](double u, double v) { return Eigen::Vector3d(motion * inner(u, v)); };
  return s;
}

}  // namespace freecover::testing
