#pragma once
// URDF (parsed by urdfdom) -> KDL::Chain between two named links: the project's own converter,
// so the core needs neither kdl_parser nor ROS.

#include <freecover/robot/robot_model.hpp>

#include <kdl/chain.hpp>

#include <string>
#include <vector>

namespace freecover::detail {

/// The chain base_link -> tip_link of a URDF: one KDL segment per URDF joint, named after its child link.
struct UrdfChain {
  std::string robot_name;
  KDL::Chain chain;
  std::vector<std::string> joint_names;  ///< the movable joints, base to tip
  JointLimits limits;                    ///< position and velocity from the URDF; acceleration and jerk +inf
};

/// Parses URDF XML and extracts the chain; throws RobotModelError naming the link or joint at fault.
UrdfChain parse_urdf_chain(const std::string& xml, const std::string& base_link, const std::string& tip_link);

}  // namespace freecover::detail
