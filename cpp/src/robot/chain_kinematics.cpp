#include "robot/chain_kinematics.hpp"

namespace freecover::detail {

namespace {

Eigen::Vector3d to_eigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Matrix3d to_eigen(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  return m;
}

bool is_prismatic(KDL::Joint::JointType type) {
  return type == KDL::Joint::TransAxis || type == KDL::Joint::TransX || type == KDL::Joint::TransY ||
         type == KDL::Joint::TransZ;
}

}  // namespace

Eigen::Isometry3d ChainKinematics::Rigid::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

// A KDL segment's pose is joint.pose(q) * joint.pose(0)^-1 * tip, with joint.pose(q) a rotation
// about (translation along) the axis through the joint origin. Consecutive fixed parts are merged,
// so a walk costs one rigid product and one joint motion per movable joint.
ChainKinematics::ChainKinematics(const KDL::Chain& chain) {
  Rigid pending;  // fixed transform accumulated since the last moved axis frame
  for (const KDL::Segment& segment : chain.segments) {
    const KDL::Joint& joint = segment.getJoint();
    const KDL::Frame tip = segment.getFrameToTip();
    const Rigid to_tip{to_eigen(tip.M), to_eigen(tip.p)};
    if (joint.getType() == KDL::Joint::Fixed) {
      pending = pending * to_tip;
      continue;
    }
    Rigid to_axis_frame;
    to_axis_frame.translation = to_eigen(joint.JointOrigin());
    MovableJoint movable;
    movable.to_axis_frame = pending * to_axis_frame;
    movable.axis = to_eigen(joint.JointAxis()).normalized();
    movable.prismatic = is_prismatic(joint.getType());
    movable.to_link = Rigid{Eigen::Matrix3d::Identity(), -to_axis_frame.translation} * to_tip;
    joints_.push_back(movable);
    pending = movable.to_link;
  }
  last_to_tip_ = pending;
}

template <class Visit>
ChainKinematics::Rigid ChainKinematics::walk(const Eigen::VectorXd& q, Visit&& visit) const {
  Rigid frame;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const MovableJoint& joint = joints_[i];
    frame = frame * joint.to_axis_frame;
    if (joint.prismatic)
      frame.translation += frame.rotation * (joint.axis * q[i]);
    else
      frame.rotation = frame.rotation * Eigen::AngleAxisd(q[i], joint.axis).toRotationMatrix();
    visit(i, frame);
  }
  return frame * last_to_tip_;
}

Eigen::Isometry3d ChainKinematics::fk(const Eigen::VectorXd& q) const {
  return walk(q, [](std::size_t, const Rigid&) {}).isometry();
}

std::vector<Eigen::Isometry3d> ChainKinematics::joint_frames(const Eigen::VectorXd& q) const {
  std::vector<Eigen::Isometry3d> frames;
  frames.reserve(joints_.size() + 1);
  const Rigid tip = walk(q, [&](std::size_t i, const Rigid& moved) { frames.push_back((moved * joints_[i].to_link).isometry()); });
  frames.push_back(tip.isometry());
  return frames;
}

void ChainKinematics::fk_and_jacobian(const Eigen::VectorXd& q, Eigen::Isometry3d& pose,
                                      Eigen::Matrix<double, 6, Eigen::Dynamic>& jacobian) const {
  jacobian.resize(6, dof());
  // The walk stores each joint's axis (bottom rows) and a point on it (top rows); the linear
  // rows are finished once the tip position is known.
  const Rigid tip = walk(q, [&](std::size_t i, const Rigid& moved) {
    jacobian.col(i).tail<3>() = moved.rotation * joints_[i].axis;
    jacobian.col(i).head<3>() = moved.translation;
  });
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const Eigen::Vector3d axis = jacobian.col(i).tail<3>();
    if (joints_[i].prismatic) {
      jacobian.col(i).head<3>() = axis;
      jacobian.col(i).tail<3>().setZero();
    } else {
      jacobian.col(i).head<3>() = axis.cross(tip.translation - jacobian.col(i).head<3>());
    }
  }
  pose = tip.isometry();
}

}  // namespace freecover::detail
