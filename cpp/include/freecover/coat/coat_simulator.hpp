#pragma once
/// Paint film thickness over a mesh from a timed spray trajectory (Conner et al. 2005, IEEE T-ASE,
/// "Paint deposition modeling for trajectory planning on automotive surfaces").
///
/// The gun sits at the TCP and sprays along the TCP z axis. Its flux profile f(x, y) (micrometres/s)
/// is given on the plane normal to that axis at the nominal standoff h (x, y along TCP x, y) and
/// integrates over that plane to `flow`. A surface point s is reached by the ray from the gun through
/// s, which crosses the plane at p; Conner's eq. for a point source gives the film-build rate
///   rate(s) = f(p) * (l_p / l_s)^2 * cos(gamma_s) / cos(theta),
/// l = distance from the gun along the ray, gamma_s = angle between the ray and the surface normal at
/// s, theta = angle between the ray and the gun axis (the incidence angle on the plane). So a plate
/// farther away gets the same paint spread wider (inverse square), a tilted plate less per area
/// (cos gamma), and a face turned away (cos gamma <= 0) none. Occlusion is NOT modelled: a vertex
/// hidden behind another part of the mesh still receives paint (the plans spray convex-ish parts
/// from a short standoff, where this matters little; a ray cast per vertex and sample would cost
/// more than the rest of the simulation).

#include <freecover/geometry/mesh_index.hpp>
#include <freecover/path/trajectory_timer.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace freecover {

/// The flux profile on the plane at the nominal standoff.
enum class SprayProfile {
  Gaussian,  ///< f ~ exp(-x^2 / 2 sx^2 - y^2 / 2 sy^2); `width` = diameter holding kGaussianWidthShare of the flux
  Beta,      ///< f ~ (1 - x^2 / Rx^2 - y^2 / Ry^2)^(beta - 1) inside the ellipse; `width` = 2 Rx (holds all the flux)
};
SprayProfile spray_profile_from_string(const std::string& name);  ///< "gaussian" | "beta"; throws InvalidInputError
const char* to_string(SprayProfile profile);

/// Share of the Gaussian profile's flux inside the footprint of diameter `width` (0.95).
constexpr double kGaussianWidthShare = 0.95;

/// The spray gun (job.yaml `spray:`), SI units except the film thickness (micrometres).
struct SprayOptions {
  SprayProfile profile = SprayProfile::Gaussian;
  double width = 0.06;      ///< m, footprint diameter along TCP x on the plane at the nominal standoff, > 0
  double aspect = 1.0;      ///< footprint width along TCP y / width along TCP x (1 = circular), > 0
  double beta = 2.0;        ///< Beta profile exponent (flux ~ (1 - r^2/R^2)^(beta - 1)), >= 1
  double flow = 1.0;        ///< film-build rate, micrometres * m^2 / s: f integrated over the plane at the standoff, >= 0
  double overshoot = -1.0;  ///< m, pass run-out past the part's edge; < 0 = auto (width / 2)

  double resolved_overshoot() const { return overshoot < 0 ? width / 2 : overshoot; }
  /// Every problem, each naming its field ("spray.width must be > 0 m, got 0"); empty if valid.
  std::vector<std::string> validate() const;
};

/// f(x, y): film-build rate on the plane at the nominal standoff, micrometres/s; x, y in m along TCP x, y.
double plane_rate(const SprayOptions& spray, double x, double y);

/// Radius on the plane (m) outside which the profile is neglected: the support for Beta, the ellipse
/// holding 99.9 % of the flux for Gaussian (f below 1e-3 of its peak).
double footprint_cutoff(const SprayOptions& spray);

/// Film-build rate at surface point `point` with unit `normal` (toward the gun side), micrometres/s,
/// from the gun at `tcp` (world frame, z = spray axis) with nominal standoff `standoff` (m).
double deposition_rate(const SprayOptions& spray, double standoff, const Eigen::Isometry3d& tcp,
                       const Eigen::Vector3d& point, const Eigen::Vector3d& normal);

/// Thickness ripple left by straight parallel passes `spacing` apart (m) at constant speed, gun normal
/// to a plane at the nominal standoff: (max - min) / (2 mean) of the summed cross-profiles. The
/// cross-profile is taken across the narrower footprint axis.
double predicted_ripple(const SprayOptions& spray, double spacing);

/// The widest pass spacing (m, up to two spray widths) whose predicted ripple stays within `ripple`
/// (fraction, e.g. 0.02 = +-2 %) for every spacing within +-5 % of it (the footprint's change with the
/// standoff tolerance and the tilt), all of the range scanned (a beta profile's ripple is not monotone:
/// past its first bump lie spacings that flatten the sum). With `pitch` > 0 (m, the cells' row pitch: a
/// raster along a grid axis rounds its spacing down to whole rows) only multiples of `pitch` count, else
/// steps of width / 1000. None qualifying: the smallest candidate.
double flat_coat_spacing(const SprayOptions& spray, double ripple = 0.02, double pitch = 0.0);

/// Area-weighted statistics of the thickness over the counted vertices (micrometres).
struct CoatStats {
  double mean_um = 0, std_um = 0, cv = 0, min_um = 0, max_um = 0;
  double within_10pct = 0;  ///< share of the counted area whose thickness is within +-10 % of the mean
  double area_m2 = 0;       ///< counted area, m^2 (a third of each face's area per vertex)
};

/// The coat left by a plan. The statistics are taken on the uv grid's cell centres (each du * dv of
/// area), which sample the surface evenly however coarse the mesh is.
struct CoatResult {
  Eigen::VectorXd thickness;       ///< per mesh vertex, micrometres
  std::vector<char> counted;       ///< per vertex: 1 when inside the band (uv at least spray.width / 2 from the boundary)
  Eigen::VectorXd cell_thickness;  ///< per grid cell centre, micrometres
  std::vector<char> cell_counted;  ///< per cell: 1 when its centre is inside the band; these enter `stats`
  CoatStats stats;
};

/// Deposits paint over a fixed mesh. Build once per mesh; simulate() is const.
class CoatSimulator {
 public:
  /// `mesh` in the frame of the poses (world); normals are the winding normals times `normal_sign`
  /// (+1 / -1, the tool side). Throws InvalidInputError for bad spray options or standoff.
  CoatSimulator(const MeshIndex& mesh, int normal_sign, SprayOptions spray, double standoff);
  /// Deposits at the given points (rows, world frame) with unit normals toward the gun side instead of
  /// the vertices; `mesh` is still used to find where the spray axis hits.
  CoatSimulator(const MeshIndex& mesh, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points,
                const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& normals, SprayOptions spray,
                double standoff);

  /// Thickness per vertex or point (micrometres): sum over the samples of rate * dt, dt the trapezoid weight
  /// of each sample time (s, increasing). `spray`: per sample 1 = spraying, 0 = off; empty = all on.
  /// Only points near the spot are visited: within 1.25 * footprint_cutoff * (l0 / standoff) / max(cos t, 0.5)
  /// of where the axis hits the mesh (l0 = that distance, t = angle between the axis and that face's
  /// normal), or 2.5 * footprint_cutoff of the nominal spot when the axis misses.
  Eigen::VectorXd simulate(const std::vector<Eigen::Isometry3d>& tcp, const std::vector<double>& time,
                           const std::vector<int>& spray = {}) const;

  /// The same along a timed joint trajectory: TCP pose = robot.fk(q) * tool per sample.
  Eigen::VectorXd simulate(const RobotModel& robot, const Eigen::Isometry3d& tool, const Trajectory& trajectory,
                           const std::vector<int>& spray = {}) const;

  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& normals() const { return normals_; }

 private:
  void check_options() const;
  void build_grid();
  const MeshIndex& mesh_;
  SprayOptions spray_;
  double standoff_;
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points_, normals_;
  double cell_;  // m, edge of the vertex hash grid (the footprint cutoff)
  std::vector<std::pair<long long, std::pair<int, int>>> cells_;  // sorted cell key -> [begin, end) in order_
  std::vector<int> order_;                                        // vertex indices sorted by cell key
};

/// 1 for each vertex whose (u, v) is known and at least `band` (m) from every edge of the uv boundary
/// polygons, else 0. `vertex_uv`: one row per vertex, NaN where unknown.
std::vector<char> vertices_inside_band(const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& vertex_uv,
                                       const std::vector<std::vector<Eigen::Vector2d>>& boundary, double band);

/// Area-weighted statistics of `thickness` (per vertex, micrometres) over the vertices with counted = 1.
CoatStats coat_statistics(const MeshIndex& mesh, const Eigen::VectorXd& thickness, const std::vector<char>& counted);
/// The same with an explicit area (m^2) per sample.
CoatStats coat_statistics(const Eigen::VectorXd& thickness, const Eigen::VectorXd& area, const std::vector<char>& counted);

}  // namespace freecover
