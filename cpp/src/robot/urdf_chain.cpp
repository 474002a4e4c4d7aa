#include "robot/urdf_chain.hpp"

#include <freecover/error.hpp>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <exception>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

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

// Levenshtein distance, for "did you mean" lists.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The (up to) three link names nearest to `name`, comma-separated.
std::string nearest_links(const urdf::ModelInterface& model, const std::string& name) {
  std::vector<std::pair<size_t, std::string>> ranked;
  for (const auto& [link_name, link] : model.links_) ranked.emplace_back(edit_distance(name, link_name), link_name);
  std::sort(ranked.begin(), ranked.end());
  std::string nearest;
  for (size_t i = 0; i < std::min<size_t>(3, ranked.size()); ++i)
    nearest += (i ? ", " : "") + ranked[i].second;
  return nearest;
}

urdf::LinkConstSharedPtr find_link(const urdf::ModelInterface& model, const std::string& name, const char* role) {
  urdf::LinkConstSharedPtr link = model.getLink(name);
  if (!link)
    throw RobotModelError("URDF robot '" + model.getName() + "' has no link named '" + name + "' (" + role +
                          "); nearest: " + nearest_links(model, name));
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
  const std::string which = "joint '" + joint.name + "' (" + type_name(joint) + ")";
  if (!joint.limits)
    throw RobotModelError(which + " has no <limit>: give it <limit velocity=\"...\" effort=\"...\"/> (rad/s)");
  // URDF files write velocity="0" when they do not know the limit; timing needs a real one.
  if (!(joint.limits->velocity > 0))
    throw RobotModelError(which + " has no velocity limit (velocity=\"" + std::to_string(joint.limits->velocity) +
                          "\"): give the arm's rad/s (m/s for prismatic) in its <limit>");
  range.velocity = joint.limits->velocity;
  if (joint.type == urdf::Joint::CONTINUOUS) return range;
  range.lower = joint.limits->lower;
  range.upper = joint.limits->upper;
  if (!(range.lower <= range.upper))
    throw RobotModelError(which + " has lower limit " + std::to_string(range.lower) + " above its upper limit " +
                          std::to_string(range.upper));
  if (range.lower == range.upper)
    throw RobotModelError(which + " cannot move: lower = upper = " + std::to_string(range.lower) +
                          " (a <limit> without lower/upper); give its range, or make it fixed");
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

// The text with every <!-- comment --> blanked out (newlines kept, so offsets and lines still match).
std::string without_comments(const std::string& xml) {
  std::string text = xml;
  for (size_t open = text.find("<!--"); open != std::string::npos; open = text.find("<!--", open)) {
    const size_t close = text.find("-->", open + 4);
    const size_t end = close == std::string::npos ? text.size() : close + 3;
    for (size_t i = open; i < end; ++i)
      if (text[i] != '\n') text[i] = ' ';
    open = end;
  }
  return text;
}

int line_of(const std::string& text, size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
}

// "joint 'x'" or "link 'y'" for the last <joint> or <link> element opened before `offset`, or "".
std::string element_at(const std::string& text, size_t offset) {
  const size_t joint = text.rfind("<joint", offset), link = text.rfind("<link", offset);
  size_t start = joint == std::string::npos ? link : (link == std::string::npos ? joint : std::max(joint, link));
  if (start == std::string::npos) return "";
  const std::string kind = start == joint ? "joint" : "link";
  const size_t name = text.find("name=", start);
  const size_t tag_end = text.find('>', start);
  if (name == std::string::npos || name > tag_end || name + 6 >= text.size()) return kind;
  const char quote = text[name + 5];
  const size_t close = text.find(quote, name + 6);
  return kind + " '" + text.substr(name + 6, close - name - 6) + "'";
}

// xacro source instead of its output: urdfdom reads "${d1}" as a number 0 or a name, and ignores
// <xacro:include>, so both are found here, before parsing.
void reject_xacro(const std::string& xml) {
  const std::string text = without_comments(xml);
  size_t at = std::string::npos;
  char closer = 0;
  for (const auto& [marker, close] : {std::pair{"${", '}'}, std::pair{"$(", ')'}, std::pair{"<xacro:", '>'}}) {
    const size_t found = text.find(marker);
    if (found < at) {
      at = found;
      closer = close;
    }
  }
  if (at == std::string::npos) return;
  const size_t end = std::min(text.find(closer, at), at + 60);
  const std::string snippet = text.substr(at, end - at + 1);
  const std::string element = element_at(text, at);
  throw RobotModelError("line " + std::to_string(line_of(text, at)) + (element.empty() ? "" : " (" + element + ")") +
                        ": '" + snippet + "' looks like an unexpanded xacro: run xacro first");
}

// What urdfdom says through console_bridge while it parses (it returns only a null model), kept
// instead of printed so the error is one line. console_bridge has one global handler, so one parse
// at a time; the previous handler is back when this goes out of scope.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() : lock_(mutex()) { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    std::string line = text;
    std::replace(line.begin(), line.end(), '\n', ' ');
    messages_ += (messages_.empty() ? "" : "; ") + line;
  }
  /// "; "-separated, or "".
  const std::string& messages() const { return messages_; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  std::string messages_;
};

// A hint for what urdfdom calls "Error document empty" or "Error parsing Element".
std::string xml_hint(const std::string& xml) {
  const size_t first = xml.find_first_not_of(" \t\r\n\xEF\xBB\xBF");
  if (first == std::string::npos) return "";
  if (xml[first] != '<') return " (this is not XML: it starts with '" + xml.substr(first, 20) + "')";
  const std::string text = without_comments(xml);
  const size_t last = text.find_last_not_of(" \t\r\n");
  if (text.rfind("</robot>") == std::string::npos || last + 1 != text.rfind("</robot>") + 8)
    return " (the text does not end with </robot>: truncated?)";
  return "";
}

urdf::ModelInterfaceSharedPtr parse_model(const std::string& xml) {
  if (std::all_of(xml.begin(), xml.end(), [](unsigned char c) { return std::isspace(c); }))
    throw RobotModelError("URDF text is empty");
  reject_xacro(xml);
  CapturedLog log;
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw RobotModelError(std::string("URDF is invalid: ") + e.what() +
                          (log.messages().empty() ? "" : "; " + log.messages()));
  }
  if (!model)
    throw RobotModelError("URDF is invalid: " + (log.messages().empty() ? "urdfdom gives no reason" : log.messages()) +
                          xml_hint(xml));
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
