#include "freecover/collision/collision_world.hpp"

#include "freecover/error.hpp"

#include <cmath>

namespace freecover {

namespace {

constexpr double kHalfPi = 1.57079632679489661923;

/// A capsule of franka_description's self-collision model: centre `xyz` in the link frame, along the
/// link's x, y or z axis.
CollisionBody capsule(const std::string& name, char axis, const Eigen::Vector3d& xyz, double radius, double length) {
  CollisionBody body{name, CollisionShape::make_capsule(radius, length), Eigen::Isometry3d::Identity()};
  body.pose.translation() = xyz;
  if (axis == 'x') body.pose.linear() = Eigen::AngleAxisd(kHalfPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  if (axis == 'y') body.pose.linear() = Eigen::AngleAxisd(kHalfPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return body;
}

}  // namespace

CollisionShape CollisionShape::make_box(const Eigen::Vector3d& size) {
  if (!(size.allFinite() && size.minCoeff() > 0)) throw InvalidInputError("a box needs three side lengths > 0 m");
  CollisionShape s;
  s.kind = Kind::Box;
  s.box = size;
  return s;
}

CollisionShape CollisionShape::make_sphere(double radius) {
  if (!(std::isfinite(radius) && radius > 0)) throw InvalidInputError("a sphere needs a radius > 0 m");
  CollisionShape s;
  s.kind = Kind::Sphere;
  s.radius = radius;
  return s;
}

CollisionShape CollisionShape::make_cylinder(double radius, double length) {
  if (!(std::isfinite(radius) && radius > 0 && std::isfinite(length) && length > 0))
    throw InvalidInputError("a cylinder needs a radius and a length > 0 m");
  CollisionShape s;
  s.kind = Kind::Cylinder;
  s.radius = radius;
  s.length = length;
  return s;
}

CollisionShape CollisionShape::make_capsule(double radius, double length) {
  if (!(std::isfinite(radius) && radius > 0 && std::isfinite(length) && length >= 0))
    throw InvalidInputError("a capsule needs a radius > 0 m and a length >= 0 m");
  CollisionShape s;
  s.kind = Kind::Capsule;
  s.radius = radius;
  s.length = length;
  return s;
}

CollisionShape CollisionShape::make_mesh(Vertices vertices, Faces faces) {
  validate_mesh(vertices, faces);
  CollisionShape s;
  s.kind = Kind::Mesh;
  s.vertices = std::move(vertices);
  s.faces = std::move(faces);
  return s;
}

const char* to_string(CollisionShape::Kind kind) {
  switch (kind) {
    case CollisionShape::Kind::Box: return "box";
    case CollisionShape::Kind::Sphere: return "sphere";
    case CollisionShape::Kind::Cylinder: return "cylinder";
    case CollisionShape::Kind::Capsule: return "capsule";
    case CollisionShape::Kind::Mesh: return "mesh";
  }
  return "box";
}

// franka_description (franka_ros, robots/common/franka_arm.xacro) models each link for the robot's own
// self-collision check as capsules (a cylinder with a sphere at each end, safety_distance 0); the numbers
// below are those capsules in freecover's link frames, which match franka_description's. panda_link7's
// capsules are given there in a frame turned by pi/4 about z. For panda_paper the offsets along the
// three long links are scaled by the paper's link lengths over the datasheet's.
std::vector<std::pair<std::string, CollisionBody>> builtin_collision_bodies(const RobotModel& robot) {
  const std::string& name = robot.builtin_name();
  if (name != "panda" && name != "panda_paper") return {};
  const bool paper = name == "panda_paper";
  const double s1 = paper ? 0.3 / 0.333 : 1.0, s3 = paper ? 0.3 / 0.316 : 1.0, s5 = paper ? 0.3 / 0.384 : 1.0;
  std::vector<std::pair<std::string, CollisionBody>> bodies = {
      {"panda_link0", capsule("panda_link0", 'x', {-0.075, 0, 0.06}, 0.06, 0.03)},
      {"panda_link1", capsule("panda_link1", 'z', {0, 0, -0.1915 * s1}, 0.06, 0.283 * s1)},
      {"panda_link2", capsule("panda_link2", 'z', {0, 0, 0}, 0.06, 0.12)},
      {"panda_link3", capsule("panda_link3", 'z', {0, 0, -0.145 * s3}, 0.06, 0.15 * s3)},
      {"panda_link4", capsule("panda_link4", 'z', {0, 0, 0}, 0.06, 0.12)},
      {"panda_link5", capsule("panda_link5", 'z', {0, 0, -0.26 * s5}, 0.06, 0.10 * s5)},
      {"panda_link5", capsule("panda_link5#1", 'z', {0, 0.08, -0.13 * s5}, 0.025, 0.14 * s5)},
      {"panda_link6", capsule("panda_link6", 'z', {0, 0, -0.03}, 0.05, 0.08)},
      {"panda_link7", capsule("panda_link7", 'z', {0, 0, 0.01}, 0.04, 0.14)},
      {"panda_link7", capsule("panda_link7#1", 'x', {0.06, 0, 0.082}, 0.03, 0.01)},
  };
  const Eigen::Isometry3d link7_sc(Eigen::AngleAxisd(kHalfPi / 2, Eigen::Vector3d::UnitZ()));
  for (auto& [link, body] : bodies)
    if (link == "panda_link7") body.pose = link7_sc * body.pose;
  return bodies;
}

// moveit_resources panda_moveit_config/config/panda_arm.xacro: the pairs its SRDF disables as "Never"
// (found by sampling with the mesh model); the adjacent ones are skipped by CollisionWorld anyway.
std::vector<std::pair<std::string, std::string>> builtin_allowed_pairs(const RobotModel& robot) {
  const std::string& name = robot.builtin_name();
  if (name != "panda" && name != "panda_paper") return {};
  const int never[][2] = {{0, 2}, {0, 3}, {0, 4}, {1, 3}, {1, 4}, {2, 4}, {2, 6}, {3, 5}, {3, 6}, {3, 7}, {4, 6}, {4, 7}};
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& p : never)
    pairs.emplace_back("panda_link" + std::to_string(p[0]), "panda_link" + std::to_string(p[1]));
  return pairs;
}

}  // namespace freecover
