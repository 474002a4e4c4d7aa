#include "freecover/coat/coat_simulator.hpp"

#include "freecover/error.hpp"

#include <algorithm>
#include <cmath>

namespace freecover {

namespace {

using Vec3 = Eigen::Vector3d;

/// Key of the hash-grid cell holding p (21 bits per axis, wraps harmlessly: a collision only adds candidates).
long long cell_key(long long i, long long j, long long k) {
  constexpr long long kMask = (1LL << 21) - 1;
  return ((i & kMask) << 42) | ((j & kMask) << 21) | (k & kMask);
}

long long cell_index(double x, double cell) { return static_cast<long long>(std::floor(x / cell)); }

/// Trapezoid weight of each sample time, s.
std::vector<double> trapezoid_weights(const std::vector<double>& time) {
  const size_t n = time.size();
  std::vector<double> w(n, 0.0);
  for (size_t i = 0; i + 1 < n; ++i) {
    const double dt = time[i + 1] - time[i];
    if (!(dt >= 0)) throw InvalidInputError("coat: sample times must increase (sample " + std::to_string(i + 1) + ")");
    w[i] += 0.5 * dt;
    w[i + 1] += 0.5 * dt;
  }
  return w;
}

}  // namespace

void CoatSimulator::check_options() const {
  std::vector<std::string> problems = spray_.validate();
  if (!(std::isfinite(standoff_) && standoff_ > 0)) problems.push_back("coat: standoff must be > 0 m");
  if (!problems.empty()) {
    std::string message;
    for (size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : "") + problems[i];
    throw InvalidInputError(message);
  }
}

CoatSimulator::CoatSimulator(const MeshIndex& mesh, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points,
                             const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& normals,
                             SprayOptions spray, double standoff)
    : mesh_(mesh), spray_(std::move(spray)), standoff_(standoff), points_(points), normals_(normals) {
  check_options();
  if (points.rows() != normals.rows() || !points.allFinite() || !normals.allFinite())
    throw InvalidInputError("coat: points and normals must be finite and as many");
  build_grid();
}

CoatSimulator::CoatSimulator(const MeshIndex& mesh, int normal_sign, SprayOptions spray, double standoff)
    : mesh_(mesh), spray_(std::move(spray)), standoff_(standoff) {
  check_options();
  const Vertices& v = mesh.vertices();
  points_ = v;
  const Faces& f = mesh.faces();
  normals_.setZero(v.rows(), 3);
  for (int i = 0; i < mesh.num_faces(); ++i) {
    const Vec3 n = mesh.face_normal(i) * (face_area(v, f, i) * normal_sign);  // area-weighted
    for (int c = 0; c < 3; ++c) normals_.row(f(i, c)) += n.transpose();
  }
  for (Eigen::Index i = 0; i < normals_.rows(); ++i) {
    const double len = normals_.row(i).norm();
    if (len > 0) normals_.row(i) /= len;
  }
  build_grid();
}

void CoatSimulator::build_grid() {
  const auto& v = points_;
  cell_ = footprint_cutoff(spray_);
  std::vector<std::pair<long long, int>> keyed(static_cast<size_t>(v.rows()));
  for (Eigen::Index i = 0; i < v.rows(); ++i)
    keyed[i] = {cell_key(cell_index(v(i, 0), cell_), cell_index(v(i, 1), cell_), cell_index(v(i, 2), cell_)),
                static_cast<int>(i)};
  std::sort(keyed.begin(), keyed.end());
  order_.resize(keyed.size());
  for (size_t i = 0; i < keyed.size(); ++i) {
    order_[i] = keyed[i].second;
    if (i == 0 || keyed[i].first != keyed[i - 1].first) cells_.push_back({keyed[i].first, {int(i), int(i)}});
    cells_.back().second.second = static_cast<int>(i + 1);
  }
}

Eigen::VectorXd CoatSimulator::simulate(const std::vector<Eigen::Isometry3d>& tcp, const std::vector<double>& time,
                                        const std::vector<int>& spray) const {
  if (tcp.size() != time.size())
    throw InvalidInputError("coat: " + std::to_string(tcp.size()) + " poses but " + std::to_string(time.size()) +
                            " sample times");
  if (!spray.empty() && spray.size() != time.size())
    throw InvalidInputError("coat: the spray mask has " + std::to_string(spray.size()) + " entries for " +
                            std::to_string(time.size()) + " samples");
  const std::vector<double> weight = trapezoid_weights(time);
  const auto& v = points_;
  Eigen::VectorXd thickness = Eigen::VectorXd::Zero(v.rows());
  if (spray_.flow == 0.0) return thickness;
  const double cutoff = footprint_cutoff(spray_);
  const auto key_less = [](const std::pair<long long, std::pair<int, int>>& c, long long key) { return c.first < key; };

  for (size_t s = 0; s < tcp.size(); ++s) {
    if ((!spray.empty() && spray[s] == 0) || weight[s] == 0.0) continue;
    const Eigen::Isometry3d& pose = tcp[s];
    const Vec3 gun = pose.translation(), axis = pose.linear().col(2);
    Vec3 centre = gun + standoff_ * axis;
    double reach = standoff_, cos_tilt = 1.0;
    if (const auto hit = mesh_.first_hit(gun, axis, 3.0 * standoff_)) {
      centre = hit->point;
      reach = hit->distance;
      cos_tilt = std::abs(mesh_.face_normal(hit->face).dot(axis));
    }
    // The footprint on a plane tilted by t stretches by about 1 / cos t; beyond 60 deg, or off the
    // part, the ball is 2.5 footprints wide.
    const double radius = 1.25 * cutoff * std::max(reach, 1e-3 * standoff_) / standoff_ / std::max(cos_tilt, 0.5);
    const double r2 = radius * radius;
    const long long lo[3] = {cell_index(centre.x() - radius, cell_), cell_index(centre.y() - radius, cell_),
                             cell_index(centre.z() - radius, cell_)};
    const long long hi[3] = {cell_index(centre.x() + radius, cell_), cell_index(centre.y() + radius, cell_),
                             cell_index(centre.z() + radius, cell_)};
    for (long long i = lo[0]; i <= hi[0]; ++i)
      for (long long j = lo[1]; j <= hi[1]; ++j)
        for (long long k = lo[2]; k <= hi[2]; ++k) {
          const long long key = cell_key(i, j, k);
          const auto it = std::lower_bound(cells_.begin(), cells_.end(), key, key_less);
          if (it == cells_.end() || it->first != key) continue;
          for (int o = it->second.first; o < it->second.second; ++o) {
            const int vi = order_[o];
            const Vec3 p = v.row(vi).transpose();
            if ((p - centre).squaredNorm() > r2) continue;
            thickness[vi] += weight[s] * deposition_rate(spray_, standoff_, pose, p, normals_.row(vi).transpose());
          }
        }
  }
  return thickness;
}

Eigen::VectorXd CoatSimulator::simulate(const RobotModel& robot, const Eigen::Isometry3d& tool,
                                        const Trajectory& trajectory, const std::vector<int>& spray) const {
  if (trajectory.q.rows() != static_cast<Eigen::Index>(trajectory.time.size()))
    throw InvalidInputError("coat: the trajectory has " + std::to_string(trajectory.q.rows()) + " samples but " +
                            std::to_string(trajectory.time.size()) + " times");
  std::vector<Eigen::Isometry3d> tcp(trajectory.time.size());
  for (size_t i = 0; i < tcp.size(); ++i)
    tcp[i] = robot.fk(trajectory.q.row(static_cast<Eigen::Index>(i)).transpose()) * tool;
  return simulate(tcp, trajectory.time, spray);
}

}  // namespace freecover
