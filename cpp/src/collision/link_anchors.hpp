#pragma once
// Private to the collision area: where each URDF link sits relative to the chain's moving frames.

#include <freecover/robot/robot_model.hpp>

#include <Eigen/Geometry>
#include <urdf_model/pose.h>
#include <map>
#include <string>

namespace freecover::detail {

/// A link rigidly attached to the chain: its frame = F(anchor) * offset, with F(-1) = the base frame and
/// F(i) = the child link frame of movable joint i (RobotModel::joint_frames(q)[i]).
struct LinkAnchor {
  int anchor = -1;
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
};

/// A URDF pose (metres, unit quaternion) as an isometry.
Eigen::Isometry3d to_isometry(const urdf::Pose& pose);

/// Every link of the robot's URDF that moves rigidly with the base or one chain link (fixed joints
/// only in between), by name. Links behind a movable joint off the chain (fingers) and links above
/// the base link are left out.
std::map<std::string, LinkAnchor> link_anchors(const RobotModel& robot);

}  // namespace freecover::detail
