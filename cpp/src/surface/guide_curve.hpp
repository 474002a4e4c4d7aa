#pragma once
// The curve U of a SoTR (the section by the xy-plane of S_f) and the plane P swept along it
// (private to surface/).
#include "surface/sections.hpp"

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace freecover::surface_detail {

/// Where a point stands relative to U.
struct GuideFoot {
  Eigen::Vector3d plane_normal;  ///< unit, horizontal, along the sweep: the normal of the plane P through the point
  double along;                  ///< arc length of the foot along U from p_0, m
  double turn;                   ///< angle U has turned from p_0 to the foot, rad (counter-clockwise)
  double rho;                    ///< horizontal offset of the point from U, positive to the left, m
  /// The arc length along the point's level curve from the plane P through p_0, m (see GuideCurve).
  double u() const { return along - rho * turn; }
};

/// U projected onto z = 0 of S_f, with a closest-point index over its segments (CGAL AABB tree).
/// Immutable after construction; queries are const and thread-safe.
///
/// P sweeps along U as the paper says: parallel to itself along each straight segment
/// (translation), turning about the vertical through each polyline vertex (rotation). A point at
/// horizontal offset rho from U (positive to the left of the sweep) moves (1 - kappa rho) ds when
/// its foot moves ds along U, kappa being U's curvature; so the arc length along its level curve is
/// u = s - rho * Theta(s), with s the arc length of the foot and Theta the angle U has turned
/// since p_0. On a SoTR rho is the same at every point of a level curve (the same curve C in every
/// section), so this is eqs. (7)-(8) summed in closed form.
class GuideCurve {
 public:
  /// `u` in S_f coordinates, ordered along the sweep; needs a segment of non-zero length. p_0 is
  /// the foot of the S_f origin.
  explicit GuideCurve(const Polyline& u);
  ~GuideCurve();
  GuideCurve(GuideCurve&&) noexcept;

  /// The foot of every row of `points` (S_f coordinates), in order.
  std::vector<GuideFoot> feet(const Vertices& points) const;

 private:
  struct Tree;
  /// A point on U and its segment: the best foot so far, where a closest-point search starts.
  struct Hint {
    Eigen::Vector2d point;
    int segment;
  };
  /// The foot of p measured from the start of the polyline.
  struct RawFoot {
    Eigen::Vector2d normal;  ///< plane normal
    double s;                ///< arc length of the foot along U
    double theta;            ///< angle U has turned at the foot
    double rho;              ///< horizontal offset of p from U, positive to the left
  };
  /// `hint` starts the search and becomes p's foot: the next query near p then prunes the tree at once.
  RawFoot raw_foot(const Eigen::Vector3d& p, Hint& hint) const;

  std::vector<Eigen::Vector2d> points_;
  std::vector<Eigen::Vector2d> direction_;  ///< unit direction of each segment
  std::vector<double> arc_;                 ///< arc length at each point
  std::vector<double> turn_;                ///< angle turned (rad, counter-clockwise) by each segment since the first
  bool closed_ = false;
  RawFoot p0_{};  ///< the foot of the S_f origin
  std::unique_ptr<Tree> tree_;
};

}  // namespace freecover::surface_detail
