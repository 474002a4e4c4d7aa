#include "surface/sections.hpp"

#include "surface/mesh_topology.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace freecover::surface_detail {

namespace {

/// One straight piece of a section inside one face; its ends lie on two edges of the face.
struct FaceSegment {
  std::uint64_t key[2];
  Eigen::Vector3d point[2];
  int face;
};

std::vector<FaceSegment> face_segments(const Vertices& vertices, const Faces& faces, const std::vector<double>& height,
                                   bool zero_counts_above) {
  const auto above = [&](int v) { return zero_counts_above ? height[v] >= 0.0 : height[v] > 0.0; };
  std::vector<FaceSegment> segments;
  for (int f = 0; f < static_cast<int>(faces.rows()); ++f) {
    FaceSegment s{};
    int found = 0;
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c);
      const int b = faces(f, (c + 1) % 3);
      if (above(a) == above(b)) continue;
      const double t = height[a] / (height[a] - height[b]);
      s.key[found] = edge_key(a, b);
      s.point[found] = Eigen::Vector3d(vertices.row(a)) + t * (Eigen::Vector3d(vertices.row(b)) - Eigen::Vector3d(vertices.row(a)));
      ++found;
    }
    if (found == 2) {
      s.face = f;
      segments.push_back(s);
    }
  }
  return segments;
}

/// Chains segments that share an edge crossing. Slot 2*s + e is end e of segment s.
std::vector<Polyline> chain(const std::vector<FaceSegment>& segments) {
  const int num_slots = 2 * static_cast<int>(segments.size());
  std::vector<std::pair<std::uint64_t, int>> slots;
  slots.reserve(num_slots);
  for (int s = 0; s < static_cast<int>(segments.size()); ++s)
    for (int e = 0; e < 2; ++e) slots.emplace_back(segments[s].key[e], 2 * s + e);
  std::sort(slots.begin(), slots.end());
  std::vector<int> link(num_slots, -1);
  for (std::size_t i = 0; i + 1 < slots.size(); ++i)
    if (slots[i].first == slots[i + 1].first) {  // a non-manifold edge links its first two faces only
      link[slots[i].second] = slots[i + 1].second;
      link[slots[i + 1].second] = slots[i].second;
      ++i;
    }

  std::vector<char> used(segments.size(), 0);
  std::vector<Polyline> result;
  const auto walk = [&](int slot) {
    Polyline line;
    line.points.push_back(segments[slot / 2].point[slot % 2]);
    while (slot >= 0 && !used[slot / 2]) {
      const int s = slot / 2;
      used[s] = 1;
      line.points.push_back(segments[s].point[1 - slot % 2]);
      line.faces.push_back(segments[s].face);
      slot = link[slot ^ 1];
    }
    line.closed = slot >= 0;
    result.push_back(std::move(line));
  };
  for (int slot = 0; slot < num_slots; ++slot)
    if (link[slot] < 0 && !used[slot / 2]) walk(slot);
  for (int s = 0; s < static_cast<int>(segments.size()); ++s)
    if (!used[s]) walk(2 * s);
  return result;
}

Eigen::Vector3d crossing(const Eigen::Vector3d& p, const Eigen::Vector3d& q, double hp, double hq) {
  return p + (q - p) * (hp / (hp - hq));
}

double segment_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

/// A closed polyline re-started at point `first` (the repeated end point moves with it).
Polyline rotated(const Polyline& loop, std::size_t first) {
  Polyline out;
  out.closed = true;
  const std::size_t n = loop.faces.size();
  for (std::size_t i = 0; i < n; ++i) {
    out.points.push_back(loop.points[(first + i) % n]);
    out.faces.push_back(loop.faces[(first + i) % n]);
  }
  out.points.push_back(out.points.front());
  return out;
}

}  // namespace

double Polyline::length() const {
  double total = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) total += (points[i] - points[i - 1]).norm();
  return total;
}

std::vector<Polyline> plane_section(const Vertices& vertices, const Faces& faces, const Eigen::Vector3d& normal,
                                    double offset, double tolerance) {
  std::vector<double> height(vertices.rows());
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    height[v] = normal.dot(Eigen::Vector3d(vertices.row(v))) - offset;
    if (std::abs(height[v]) <= tolerance) height[v] = 0.0;
  }
  std::vector<FaceSegment> segments = face_segments(vertices, faces, height, false);
  if (segments.empty()) segments = face_segments(vertices, faces, height, true);
  std::vector<Polyline> pieces = chain(segments);
  for (Polyline& piece : pieces)  // a vertex within the tolerance, counted on the plane, onto it
    for (Eigen::Vector3d& p : piece.points) p -= (normal.dot(p) - offset) * normal;
  return pieces;
}

std::vector<Polyline> clip_to_half_space(const std::vector<Polyline>& polylines, const Eigen::Vector3d& direction) {
  std::vector<Polyline> result;
  for (const Polyline& input : polylines) {
    const auto below = [&](const Eigen::Vector3d& p) { return direction.dot(p) < 0.0; };
    if (std::none_of(input.points.begin(), input.points.end(), below)) {
      result.push_back(input);
      continue;
    }
    Polyline line = input;
    if (line.closed) {  // start outside so that no kept piece wraps around the start
      const auto first = std::find_if(line.points.begin(), line.points.end(), below) - line.points.begin();
      line = rotated(line, static_cast<std::size_t>(first));
    }
    Polyline piece;
    for (std::size_t i = 0; i + 1 < line.points.size(); ++i) {
      const Eigen::Vector3d& p = line.points[i];
      const Eigen::Vector3d& q = line.points[i + 1];
      const double hp = direction.dot(p);
      const double hq = direction.dot(q);
      if (hp < 0.0 && hq < 0.0) continue;
      if (hp < 0.0) {
        piece.points = {crossing(p, q, hp, hq)};
        piece.faces.clear();
      } else if (piece.points.empty()) {
        piece.points = {p};
      }
      piece.faces.push_back(line.faces[i]);
      if (hq < 0.0) {
        piece.points.push_back(crossing(p, q, hp, hq));
        result.push_back(std::move(piece));
        piece = Polyline{};
      } else {
        piece.points.push_back(q);
      }
    }
    if (!piece.faces.empty()) result.push_back(std::move(piece));
  }
  return result;
}

double distance_to(const Polyline& polyline, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  if (polyline.points.size() == 1) return (polyline.points.front() - p).norm();
  for (std::size_t i = 0; i + 1 < polyline.points.size(); ++i)
    best = std::min(best, segment_distance(polyline.points[i], polyline.points[i + 1], p));
  return best;
}

void start_near(Polyline& polyline, const Eigen::Vector3d& p) {
  if (polyline.points.empty()) return;
  if (!polyline.closed) {
    if ((polyline.points.back() - p).norm() < (polyline.points.front() - p).norm()) {
      std::reverse(polyline.points.begin(), polyline.points.end());
      std::reverse(polyline.faces.begin(), polyline.faces.end());
    }
    return;
  }
  std::size_t nearest = 0;
  for (std::size_t i = 1; i + 1 < polyline.points.size(); ++i)
    if ((polyline.points[i] - p).norm() < (polyline.points[nearest] - p).norm()) nearest = i;
  polyline = rotated(polyline, nearest);
}

}  // namespace freecover::surface_detail
