#include "collision/link_anchors.hpp"

#include "freecover/error.hpp"

#include <urdf_parser/urdf_parser.h>

namespace freecover::detail {

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const urdf::Rotation& r = pose.rotation;
  t.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

namespace {

/// Adds `link` and, through fixed joints, its descendants, all rigid with `anchor`.
void add_rigid_subtree(const urdf::Link& link, const LinkAnchor& at, const std::map<std::string, int>& chain_children,
                       std::map<std::string, LinkAnchor>& out) {
  out[link.name] = at;
  for (const urdf::JointSharedPtr& joint : link.child_joints) {
    const auto on_chain = chain_children.find(joint->child_link_name);
    const urdf::LinkConstSharedPtr child = [&] {
      for (const urdf::LinkSharedPtr& c : link.child_links)
        if (c->name == joint->child_link_name) return urdf::LinkConstSharedPtr(c);
      return urdf::LinkConstSharedPtr();
    }();
    if (!child) continue;
    if (on_chain != chain_children.end()) {
      add_rigid_subtree(*child, LinkAnchor{on_chain->second, Eigen::Isometry3d::Identity()}, chain_children, out);
    } else if (joint->type == urdf::Joint::FIXED) {
      add_rigid_subtree(*child, LinkAnchor{at.anchor, at.offset * to_isometry(joint->parent_to_joint_origin_transform)},
                        chain_children, out);
    }
  }
}

}  // namespace

std::map<std::string, LinkAnchor> link_anchors(const RobotModel& robot) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(robot.urdf());
  if (!model) throw RobotModelError("URDF of robot '" + robot.name() + "' cannot be parsed for its links");
  // The child link of each movable chain joint, by joint index (walked up from the tip).
  std::map<std::string, int> chain_children;
  int index = robot.dof();
  for (urdf::LinkConstSharedPtr link = model->getLink(robot.tip_link()); link && link->name != robot.base_link();
       link = link->getParent()) {
    if (!link->parent_joint) break;
    if (link->parent_joint->type != urdf::Joint::FIXED) chain_children[link->name] = --index;
  }
  std::map<std::string, LinkAnchor> out;
  const urdf::LinkConstSharedPtr base = model->getLink(robot.base_link());
  if (base) add_rigid_subtree(*base, LinkAnchor{}, chain_children, out);
  return out;
}

}  // namespace freecover::detail
