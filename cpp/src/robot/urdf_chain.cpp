#include "robot/urdf_chain.hpp"

#include <freecover/error.hpp>

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <exception>
#include <limits>

namespace freecover::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KDL::Frame to_kdl(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  const urdf::Vector3& p = pose.position;
  return KDL::Frame(KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w), KDL::Vector(p.x, p.y, p.z));
}

std::string type_name(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FIXED: return "fixed";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    default: return "unknown";
  }
}

urdf::LinkConstSharedPtr find_link(const urdf::ModelInterface& model, const std::string& name, const char* role) {
  urdf::LinkConstSharedPtr link = model.getLink(name);
  if (!link) throw RobotModelError("URDF robot '" + model.getName() + "' has no link named '" + name + "' (" + role + ")");
  return link;
}

// The URDF joints from base_link down to tip_link, base first (walked upward from the tip).
std::vector<urdf::JointConstSharedPtr> joints_between(const urdf::ModelInterface& model, const std::string& base_link,
                                                      const std::string& tip_link) {
  find_link(model, base_link, "base_link");
  urdf::LinkConstSharedPtr link = find_link(model, tip_link, "tip_link");
  std::vector<urdf::JointConstSharedPtr> joints;
  while (link->name != base_link) {
    if (!link->parent_joint)
      throw RobotModelError("URDF robot '" + model.getName() + "' has no chain from base link '" + base_link +
                            "' to tip link '" + tip_link + "': '" + tip_link + "' is not a descendant of '" +
                            base_link + "'");
    joints.push_back(link->parent_joint);
    link = link->getParent();
  }
  std::reverse(joints.begin(), joints.end());
  return joints;
}

KDL::Segment to_segment(const urdf::Joint& joint) {
  const KDL::Frame origin = to_kdl(joint.parent_to_joint_origin_transform);
  if (joint.type == urdf::Joint::FIXED)
    return KDL::Segment(joint.child_link_name, KDL::Joint(joint.name, KDL::Joint::Fixed), origin);
  const bool movable = joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS ||
                       joint.type == urdf::Joint::PRISMATIC;
  if (!movable)
    throw RobotModelError("joint '" + joint.name + "' is " + type_name(joint) +
                          ", which a serial chain cannot hold (supported: revolute, continuous, prismatic, fixed)");
  if (joint.mimic) throw RobotModelError("joint '" + joint.name + "' is a mimic joint, which is not supported inside the chain");
  const KDL::Vector axis(joint.axis.x, joint.axis.y, joint.axis.z);
  if (!(axis.Norm() > 1e-12)) throw RobotModelError("joint '" + joint.name + "' has a zero axis");
  // KDL wants the axis and origin in the parent link frame; the segment tip is the child link frame.
  const KDL::Joint::JointType type = joint.type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis;
  return KDL::Segment(joint.child_link_name, KDL::Joint(joint.name, origin.p, origin.M * (axis / axis.Norm()), type),
                      origin);
}

struct JointRange {
  double lower = -kInf, upper = kInf, velocity = kInf;
};

JointRange limits_of(const urdf::Joint& joint) {
  JointRange range;
  if (!joint.limits) return range;
  if (joint.type != urdf::Joint::CONTINUOUS) {
    range.lower = joint.limits->lower;
    range.upper = joint.limits->upper;
  }
  // URDF files write velocity="0" when they do not know the limit; treat it as not given.
  if (joint.limits->velocity > 0) range.velocity = joint.limits->velocity;
  if (!(range.lower <= range.upper))
    throw RobotModelError("joint '" + joint.name + "' has lower limit " + std::to_string(range.lower) +
                          " above its upper limit " + std::to_string(range.upper));
  return range;
}

JointLimits to_joint_limits(const std::vector<JointRange>& ranges) {
  const auto n = static_cast<Eigen::Index>(ranges.size());
  JointLimits limits;
  limits.lower.resize(n);
  limits.upper.resize(n);
  limits.velocity.resize(n);
  limits.acceleration = Eigen::VectorXd::Constant(n, kInf);
  limits.jerk = Eigen::VectorXd::Constant(n, kInf);
  for (Eigen::Index i = 0; i < n; ++i) {
    limits.lower[i] = ranges[i].lower;
    limits.upper[i] = ranges[i].upper;
    limits.velocity[i] = ranges[i].velocity;
  }
  return limits;
}

urdf::ModelInterfaceSharedPtr parse_model(const std::string& xml) {
  if (std::all_of(xml.begin(), xml.end(), [](unsigned char c) { return std::isspace(c); }))
    throw RobotModelError("URDF text is empty");
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw RobotModelError(std::string("URDF is invalid: ") + e.what());
  }
  // urdfdom reports the cause through console_bridge (stderr), not to the caller.
  if (!model) throw RobotModelError("URDF is invalid: not well-formed XML or not a valid <robot> (details on stderr)");
  return model;
}

}  // namespace

UrdfChain parse_urdf_chain(const std::string& xml, const std::string& base_link, const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = parse_model(xml);
  UrdfChain result;
  result.robot_name = model->getName();
  std::vector<JointRange> ranges;
  for (const urdf::JointConstSharedPtr& joint : joints_between(*model, base_link, tip_link)) {
    result.chain.addSegment(to_segment(*joint));
    if (joint->type == urdf::Joint::FIXED) continue;
    result.joint_names.push_back(joint->name);
    ranges.push_back(limits_of(*joint));
  }
  result.limits = to_joint_limits(ranges);
  return result;
}

}  // namespace freecover::detail
