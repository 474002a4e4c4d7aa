#include "surface/section_arc_length.hpp"

#include <Eigen/Geometry>  // cross()
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace freecover::surface_detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Lengths along the tangent (tangent_passes > 0): a piece tilted out of the section tangent by more
// than this (cosine of 25 deg) is the shape, not the noise the smoothing left (a few degrees): a
// crease, where the vertex normal is the mean of the two sides, or a step. It keeps its own length.
const double kMaxNoiseTiltCos = std::cos(25.0 * 3.14159265358979323846 / 180.0);
// The normals for the section tangents are averaged over faces within 30 deg of the vertex's normal:
// the smoothed copy's noise tilts faces by a few degrees, a crease by tens.
const double kCreaseCos = std::cos(30.0 * 3.14159265358979323846 / 180.0);

int sign_of(double x, double tolerance) { return x > tolerance ? 1 : (x < -tolerance ? -1 : 0); }

/// The vertex normals averaged `passes` times over the faces around each vertex (each face brings
/// those of its corners that lie within kCreaseCos of the vertex's own: a crease's two sides are not
/// mixed, nor is a side with the normal of a vertex on the crease, which lies between them), unit.
std::vector<Eigen::Vector3d> averaged_normals(const Faces& faces, const MeshTopology& topology, int num_vertices,
                                              int passes) {
  std::vector<Eigen::Vector3d> normal(num_vertices), sum(num_vertices);
  for (int v = 0; v < num_vertices; ++v) normal[v] = topology.vertex_normal(v);
  for (int pass = 0; pass < passes; ++pass) {
    sum = normal;
    for (Eigen::Index f = 0; f < faces.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        const int a = faces(f, c), b = faces(f, (c + 1) % 3);  // each pair of corners once, both ways
        sum[a] += normal[a];
        if (normal[a].dot(normal[b]) >= kCreaseCos) {
          sum[a] += normal[b];
          sum[b] += normal[a];
        }
      }
    for (int v = 0; v < num_vertices; ++v)
      if (sum[v].norm() > 0.0) normal[v] = sum[v].normalized();
  }
  return normal;
}

}  // namespace

/// The state of one propagation: values grow away from the seeds along `direction`.
class SectionArcLength::Sweep {
 public:
  Sweep(const SectionArcLength& owner, int direction)
      : owner_(owner),
        direction_(direction),
        value_(owner.vertices_.rows(), kNaN),
        queued_(owner.vertices_.rows(), std::numeric_limits<double>::infinity()),
        settled_(owner.vertices_.rows(), 0),
        extrapolate_(owner.vertices_.rows(), 0) {}

  void seed(int v, double value) { push(value, v); }
  /// v takes its value from neighbours (no face feeds it).
  void mark_extrapolated(int v) { extrapolate_[v] = 1; }
  const std::vector<double>& values() const { return value_; }

  void run() {
    while (!heap_.empty()) {
      const auto [value, v] = heap_.top();
      heap_.pop();
      if (!settled_[v]) settle(v, value);
    }
  }

  /// Settles what `run` could not reach but touches a settled vertex, by extrapolation; returns how many.
  int fallback() {
    int count = 0;
    for (bool progress = true; progress;) {
      progress = false;
      for (int c = 0; c < static_cast<int>(value_.size()); ++c) {
        if (settled_[c]) continue;
        for (const int* f = owner_.topology_.faces_begin(c); f != owner_.topology_.faces_end(c); ++f)
          for (int corner = 0; corner < 3; ++corner) {
            const int x = owner_.faces_(*f, corner);
            if (settled_[x]) push(extrapolated(x, c), c);
          }
      }
      const std::size_t before = std::count(settled_.begin(), settled_.end(), 1);
      run();
      const std::size_t after = std::count(settled_.begin(), settled_.end(), 1);
      count += static_cast<int>(after - before);
      progress = after > before;
    }
    return count;
  }

 private:
  /// Queues a candidate value for v, unless one as low is queued already: v settles at its lowest
  /// candidate, so a higher one would only be popped and dropped.
  void push(double value, int v) {
    if (!(value < queued_[v])) return;
    queued_[v] = value;
    heap_.emplace(value, v);
  }

  void settle(int x, double value) {
    value_[x] = value;
    settled_[x] = 1;
    for (int i = owner_.using_offsets_[x]; i < owner_.using_offsets_[x + 1]; ++i) {
      const Link& link = owner_.links_[owner_.using_[i]];
      if (link.side != -direction_ || settled_[link.c]) continue;
      if (!settled_[link.a] || !settled_[link.b]) continue;
      push((1.0 - link.t) * value_[link.a] + link.t * value_[link.b] + link.length, link.c);
    }
    for (const int* f = owner_.topology_.faces_begin(x); f != owner_.topology_.faces_end(x); ++f)
      for (int corner = 0; corner < 3; ++corner) {
        const int c = owner_.faces_(*f, corner);
        if (extrapolate_[c] && !settled_[c]) push(extrapolated(x, c), c);
      }
  }

  /// Value at c continued from settled neighbour x along the section through c.
  double extrapolated(int x, int c) const {
    const Eigen::Vector3d step = owner_.vertices_.row(c) - owner_.vertices_.row(x);
    if (owner_.on_every_section(c)) return value_[x] + step.norm();
    return value_[x] + direction_ * step.dot(owner_.tangent_[c]);
  }

  using Entry = std::pair<double, int>;
  const SectionArcLength& owner_;
  int direction_;
  std::vector<double> value_;
  std::vector<double> queued_;  // lowest value queued for each vertex so far
  std::vector<char> settled_, extrapolate_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap_;
};

SectionArcLength::SectionArcLength(const Vertices& vertices, const Faces& faces, const MeshTopology& topology,
                                   SectionPlanes planes, double tolerance, int tangent_passes)
    : vertices_(vertices),
      faces_(faces),
      topology_(topology),
      planes_(std::move(planes)),
      tolerance_(tolerance),
      along_tangent_(tangent_passes > 0) {
  const int num_vertices = static_cast<int>(vertices_.rows());
  const std::vector<Eigen::Vector3d> normal = averaged_normals(faces_, topology_, num_vertices, tangent_passes);
  tangent_.resize(num_vertices);
  for (int v = 0; v < num_vertices; ++v) {
    const Eigen::Vector3d t = normal[v].cross(planes_.normal[v]);
    tangent_[v] = t.norm() > 0.0 ? Eigen::Vector3d(t.normalized()) : Eigen::Vector3d::Zero();
  }
  // Built vertex by vertex, so they come grouped by c without a sort.
  links_.reserve(2 * static_cast<std::size_t>(faces_.rows()));
  link_offsets_.assign(num_vertices + 1, 0);
  for (int c = 0; c < num_vertices; ++c) {
    if (!on_every_section(c))
      for (const int* f = topology_.faces_begin(c); f != topology_.faces_end(c); ++f) add_links(c, *f, links_);
    link_offsets_[c + 1] = static_cast<int>(links_.size());
  }
  index_links();
}

void SectionArcLength::add_links(int c, int face, std::vector<Link>& out) const {
  const Eigen::Vector3d& face_normal = topology_.face_normal(face);
  const int corner = faces_(face, 0) == c ? 0 : (faces_(face, 1) == c ? 1 : 2);
  const int a = faces_(face, (corner + 1) % 3);
  const int b = faces_(face, (corner + 2) % 3);
  const Eigen::Vector3d pc = vertices_.row(c);
  const Eigen::Vector3d pa = vertices_.row(a);
  const Eigen::Vector3d pb = vertices_.row(b);
  const Eigen::Vector3d& n = planes_.normal[c];
  const Eigen::Vector3d along = face_normal.cross(n);  // section direction in this face
  const auto on_c_side = [&](const Eigen::Vector3d& p) {
    return !planes_.half_planes || p.head<2>().dot(pc.head<2>()) >= 0.0;
  };
  const auto add = [&](int from, int to, double t, const Eigen::Vector3d& m) {
    const int side = sign_of((m - pc).dot(along), 0.0);
    const double chord = (m - pc).norm();
    const double along_t = std::abs((m - pc).dot(tangent_[c]));
    const bool noise_tilt = along_tangent_ && along_t >= kMaxNoiseTiltCos * chord;
    const double length = noise_tilt ? along_t : chord;
    if (side != 0 && on_c_side(m)) out.push_back({c, from, to, t, length, face, side});
  };
  const double da = n.dot(pa - pc);
  const double db = n.dot(pb - pc);
  const int sa = sign_of(da, tolerance_);
  const int sb = sign_of(db, tolerance_);
  if (sa * sb < 0) {
    const double t = da / (da - db);
    add(a, b, t, pa + t * (pb - pa));
  }
  if (sa == 0) add(a, a, 0.0, pa);
  if (sb == 0) add(b, b, 0.0, pb);
}

void SectionArcLength::index_links() {
  const int num_vertices = static_cast<int>(vertices_.rows());
  using_offsets_.assign(num_vertices + 1, 0);
  for (const Link& link : links_) {
    ++using_offsets_[link.a + 1];
    if (link.b != link.a) ++using_offsets_[link.b + 1];
  }
  for (int v = 0; v < num_vertices; ++v) using_offsets_[v + 1] += using_offsets_[v];
  using_.resize(using_offsets_.back());
  std::vector<int> fill(using_offsets_.begin(), using_offsets_.end() - 1);
  for (int i = 0; i < static_cast<int>(links_.size()); ++i) {
    using_[fill[links_[i].a]++] = i;
    if (links_[i].b != links_[i].a) using_[fill[links_[i].b]++] = i;
  }
}

ArcLengths SectionArcLength::from_boundary(int direction, const std::vector<int>& axis_starts) const {
  Sweep sweep(*this, direction);
  for (int v : axis_starts) sweep.seed(v, 0.0);
  for (int v = 0; v < static_cast<int>(vertices_.rows()); ++v) {
    if (on_every_section(v)) {
      sweep.mark_extrapolated(v);  // seeded above when it is a start
      continue;
    }
    int behind = 0, ahead = 0;
    for (int i = link_offsets_[v]; i < link_offsets_[v + 1]; ++i) (links_[i].side == direction ? ahead : behind)++;
    if (behind > 0) continue;
    if (ahead > 0 && topology_.on_boundary(v))
      sweep.seed(v, 0.0);  // a section starts here
    else
      sweep.mark_extrapolated(v);
  }
  sweep.run();
  ArcLengths result;
  result.extrapolated = sweep.fallback();
  result.value = sweep.values();
  return result;
}

}  // namespace freecover::surface_detail
