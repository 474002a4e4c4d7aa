#pragma once
// Forward kinematics and the geometric Jacobian of a KDL::Chain, precomputed as plain rigid
// transforms. KDL's solvers and KDL::Joint::pose() keep mutable caches; this class keeps none, so
// every call is const, thread-safe and (for fk and fk_and_jacobian) allocation-free.

#include <kdl/chain.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace freecover::detail {

class ChainKinematics {
 public:
  /// Expects joints with scale 1 and offset 0, as parse_urdf_chain builds them (KDL has no getter
  /// to check them).
  explicit ChainKinematics(const KDL::Chain& chain);

  /// Number of movable joints N.
  int dof() const { return static_cast<int>(joints_.size()); }
  /// Pose of the tip in the base frame; q has N entries (not checked here).
  Eigen::Isometry3d fk(const Eigen::VectorXd& q) const;
  /// The child link frame of each movable joint, then the tip (N + 1 poses, base frame).
  std::vector<Eigen::Isometry3d> joint_frames(const Eigen::VectorXd& q) const;
  /// Tip pose and geometric Jacobian of the tip origin (6xN, base frame, linear rows first).
  void fk_and_jacobian(const Eigen::VectorXd& q, Eigen::Isometry3d& pose,
                       Eigen::Matrix<double, 6, Eigen::Dynamic>& jacobian) const;

 private:
  struct Rigid {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    Rigid operator*(const Rigid& other) const {
      return {rotation * other.rotation, rotation * other.translation + translation};
    }
    Eigen::Isometry3d isometry() const;
  };
  // One movable joint. Its "axis frame" is a frame whose origin lies on the joint axis; the joint
  // rotates it about (or translates it along) `axis`.
  struct MovableJoint {
    Rigid to_axis_frame;  // from the previous joint's moved axis frame (or the base) at this joint's q = 0
    Eigen::Vector3d axis;  // unit, in the axis frame
    bool prismatic = false;
    Rigid to_link;  // from the moved axis frame to the joint's child link frame
  };

  // Walks base -> tip; calls visit(i, moved axis frame of joint i) and returns the tip pose.
  template <class Visit>
  Rigid walk(const Eigen::VectorXd& q, Visit&& visit) const;

  std::vector<MovableJoint> joints_;
  Rigid last_to_tip_;  // from the last moved axis frame (or the base) to the tip
};

}  // namespace freecover::detail
