#include "freecover/robot/robot_model.hpp"

#include "robot/builtin_robots.hpp"
#include "robot/chain_kinematics.hpp"
#include "robot/checks.hpp"
#include "robot/urdf_chain.hpp"

#include <freecover/error.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace freecover {

struct RobotModel::Impl {
  std::string name;
  std::string base_link;
  std::string tip_link;
  std::vector<std::string> joint_names;
  detail::ChainKinematics kinematics;
  std::string urdf;     // the XML the model was parsed from
  std::string builtin;  // the builtin() name, empty otherwise
};

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotModelError("cannot read URDF file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void check_limit_vector(const Eigen::VectorXd& v, int dof, const char* what) {
  if (v.size() != dof)
    throw InvalidInputError(std::string("limits.") + what + " must have " + std::to_string(dof) + " entries, got " +
                            std::to_string(v.size()));
  if (v.hasNaN()) throw InvalidInputError(std::string("limits.") + what + " has NaN entries");
}

void check_positive(const Eigen::VectorXd& v, const char* what) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!(v[i] > 0 && std::isfinite(v[i])))
      throw InvalidInputError(std::string("limits.") + what + "[" + std::to_string(i) + "] must be finite and > 0, got " +
                              std::to_string(v[i]));
}

void check_scale(double factor, const char* what) {
  if (!(factor > 0 && std::isfinite(factor)))
    throw InvalidInputError(std::string(what) + " must be finite and > 0, got " + std::to_string(factor));
}

// Where the URDF gives no acceleration or jerk (never, in URDF), the documented defaults.
std::vector<bool> fill_defaults(Eigen::VectorXd& rate, const Eigen::VectorXd& base, double factor) {
  std::vector<bool> defaulted(static_cast<size_t>(rate.size()), false);
  for (Eigen::Index i = 0; i < rate.size(); ++i)
    if (std::isinf(rate[i])) {
      rate[i] = factor * base[i];
      defaulted[static_cast<size_t>(i)] = true;
    }
  return defaulted;
}

// Clears the default flag of each joint whose value changes.
void clear_changed(std::vector<bool>& defaulted, const Eigen::VectorXd& before, const Eigen::VectorXd& after) {
  for (size_t i = 0; i < defaulted.size(); ++i)
    if (before[static_cast<Eigen::Index>(i)] != after[static_cast<Eigen::Index>(i)]) defaulted[i] = false;
}

std::string defaulted_joints(const std::vector<bool>& defaulted, const std::vector<std::string>& names) {
  std::string joints;
  for (size_t i = 0; i < defaulted.size(); ++i)
    if (defaulted[i]) joints += (joints.empty() ? "" : ", ") + names[i];
  return joints;
}

}  // namespace

RobotModel::RobotModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& base_link,
                                        const std::string& tip_link) {
  detail::UrdfChain parsed = detail::parse_urdf_chain(xml, base_link, tip_link);
  if (parsed.joint_names.empty())
    throw RobotModelError("URDF robot '" + parsed.robot_name + "': the chain from '" + base_link + "' to '" + tip_link +
                          "' has no movable joint");
  auto impl = std::make_shared<const Impl>(Impl{parsed.robot_name, base_link, tip_link, parsed.joint_names,
                                                detail::ChainKinematics(parsed.chain), xml, ""});
  RobotModel model(std::move(impl));
  JointLimits limits = parsed.limits;
  model.default_acceleration_ = fill_defaults(limits.acceleration, limits.velocity, kDefaultAccelerationPerVelocity);
  model.default_jerk_ = fill_defaults(limits.jerk, limits.acceleration, kDefaultJerkPerAcceleration);
  model.limits_ = limits;  // so that set_limits sees no change and keeps the flags
  model.set_limits(limits);
  return model;
}

RobotModel RobotModel::from_urdf_file(const std::string& path, const std::string& base_link,
                                      const std::string& tip_link) {
  const std::string xml = read_file(path);
  try {
    return from_urdf_string(xml, base_link, tip_link);
  } catch (const RobotModelError& e) {
    throw RobotModelError("URDF file '" + path + "': " + e.what());
  }
}

RobotModel RobotModel::builtin(const std::string& name) {
  for (const detail::BuiltinRobot& robot : detail::builtin_robots()) {
    if (robot.name != name) continue;
    RobotModel model = from_urdf_string(robot.urdf, robot.base_link, robot.tip_link);
    JointLimits limits = model.limits();
    limits.acceleration = Eigen::Map<const Eigen::VectorXd>(robot.acceleration.data(), robot.acceleration.size());
    limits.jerk = Eigen::Map<const Eigen::VectorXd>(robot.jerk.data(), robot.jerk.size());
    model.set_limits(limits);
    auto named = std::make_shared<Impl>(*model.impl_);
    named->builtin = name;
    model.impl_ = std::move(named);
    return model;
  }
  std::string known;
  for (const std::string& n : builtin_names()) known += (known.empty() ? "" : ", ") + n;
  throw RobotModelError("no builtin robot model named '" + name + "' (builtin: " + known + ")");
}

std::vector<std::string> RobotModel::builtin_names() {
  std::vector<std::string> names;
  for (const detail::BuiltinRobot& robot : detail::builtin_robots()) names.push_back(robot.name);
  return names;
}

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::urdf() const { return impl_->urdf; }
const std::string& RobotModel::builtin_name() const { return impl_->builtin; }
const std::string& RobotModel::base_link() const { return impl_->base_link; }
const std::string& RobotModel::tip_link() const { return impl_->tip_link; }
int RobotModel::dof() const { return impl_->kinematics.dof(); }
const std::vector<std::string>& RobotModel::joint_names() const { return impl_->joint_names; }
const JointLimits& RobotModel::limits() const { return limits_; }

void RobotModel::set_limits(const JointLimits& limits) {
  check_limit_vector(limits.lower, dof(), "lower");
  check_limit_vector(limits.upper, dof(), "upper");
  check_limit_vector(limits.velocity, dof(), "velocity");
  check_limit_vector(limits.acceleration, dof(), "acceleration");
  check_limit_vector(limits.jerk, dof(), "jerk");
  for (int i = 0; i < dof(); ++i)
    if (!(limits.lower[i] <= limits.upper[i]))
      throw InvalidInputError("limits of joint '" + impl_->joint_names[i] + "': lower " +
                              std::to_string(limits.lower[i]) + " is above upper " + std::to_string(limits.upper[i]));
  check_positive(limits.velocity, "velocity");
  check_positive(limits.acceleration, "acceleration");
  check_positive(limits.jerk, "jerk");
  if (limits_.acceleration.size() == limits.acceleration.size()) {
    clear_changed(default_acceleration_, limits_.acceleration, limits.acceleration);
    clear_changed(default_jerk_, limits_.jerk, limits.jerk);
  }
  limits_ = limits;
}

RobotModel RobotModel::with_limits(const JointLimits& limits) const {
  RobotModel copy = *this;
  copy.set_limits(limits);
  return copy;
}

RobotModel RobotModel::with_scaled_limits(double velocity, double acceleration, double jerk) const {
  check_scale(velocity, "velocity scale");
  check_scale(acceleration, "acceleration scale");
  check_scale(jerk, "jerk scale");
  RobotModel copy = *this;
  copy.limits_.velocity *= velocity;
  copy.limits_.acceleration *= acceleration;
  copy.limits_.jerk *= jerk;
  return copy;
}

const std::vector<bool>& RobotModel::default_acceleration() const { return default_acceleration_; }
const std::vector<bool>& RobotModel::default_jerk() const { return default_jerk_; }

std::vector<std::string> RobotModel::limit_warnings() const {
  std::vector<std::string> warnings;
  const std::string acceleration = defaulted_joints(default_acceleration_, joint_names());
  const std::string jerk = defaulted_joints(default_jerk_, joint_names());
  std::ostringstream rule;
  if (!acceleration.empty()) {
    rule << "no acceleration limit in the URDF for " << acceleration << ": using " << kDefaultAccelerationPerVelocity
         << " x the velocity limit (rad/s^2); set robot.limits.acceleration";
    warnings.push_back(rule.str());
  }
  if (!jerk.empty()) {
    rule.str("");
    rule << "no jerk limit in the URDF for " << jerk << ": using " << kDefaultJerkPerAcceleration
         << " x the acceleration limit (rad/s^3); set robot.limits.jerk";
    warnings.push_back(rule.str());
  }
  return warnings;
}

bool RobotModel::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  detail::check_joint_vector(q, dof(), "q");
  return (q.array() >= limits_.lower.array() - tolerance).all() && (q.array() <= limits_.upper.array() + tolerance).all();
}

Eigen::Isometry3d RobotModel::fk(const Eigen::VectorXd& q) const {
  detail::check_joint_vector(q, dof(), "q");
  return impl_->kinematics.fk(q);
}

std::vector<Eigen::Isometry3d> RobotModel::joint_frames(const Eigen::VectorXd& q) const {
  detail::check_joint_vector(q, dof(), "q");
  return impl_->kinematics.joint_frames(q);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RobotModel::jacobian(const Eigen::VectorXd& q) const {
  Eigen::Isometry3d pose;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac;
  fk_and_jacobian(q, pose, jac);
  return jac;
}

void RobotModel::fk_and_jacobian(const Eigen::VectorXd& q, Eigen::Isometry3d& pose,
                                 Eigen::Matrix<double, 6, Eigen::Dynamic>& jac) const {
  detail::check_joint_vector(q, dof(), "q");
  impl_->kinematics.fk_and_jacobian(q, pose, jac);
}

}  // namespace freecover
