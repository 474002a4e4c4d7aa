#pragma once
/// Collision checking of the arm, its tool, the part and the cell's obstacles (FCL underneath).

#include <freecover/geometry/mesh.hpp>
#include <freecover/robot/robot_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace freecover {

/// A collision shape in its own frame, metres. Cylinders and capsules lie along local z, centred.
struct CollisionShape {
  enum class Kind { Box, Sphere, Cylinder, Capsule, Mesh };
  Kind kind = Kind::Box;
  Eigen::Vector3d box = Eigen::Vector3d::Zero();  ///< Box: full side lengths x, y, z, m
  double radius = 0.0;                            ///< Sphere, Cylinder, Capsule, m
  double length = 0.0;                            ///< Cylinder: full length; Capsule: between the cap centres, m
  Vertices vertices;                              ///< Mesh, m, shape frame
  Faces faces;                                    ///< Mesh

  static CollisionShape make_box(const Eigen::Vector3d& size);
  static CollisionShape make_sphere(double radius);
  static CollisionShape make_cylinder(double radius, double length);
  static CollisionShape make_capsule(double radius, double length);
  static CollisionShape make_mesh(Vertices vertices, Faces faces);
};
const char* to_string(CollisionShape::Kind kind);

/// A named rigid body: `shape` placed at `pose` in its parent frame (a link, the tip, or world).
struct CollisionBody {
  std::string name;
  CollisionShape shape;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

/// What is checked and how close bodies may come. Job key `collision`, plus the bodies of `cell` and `robot`.
struct CollisionOptions {
  bool enabled = true;
  double clearance = 0.01;  ///< m, least distance between the tool body and the part (the spray cone is no body)
  bool self = true;         ///< check the arm's links (and the tool) against each other
  /// Pairs never checked, by body or link name (like an SRDF's disable_collisions). Adjacent links never are,
  /// nor (URDF arms) the pairs that collide at nearly every configuration (CollisionWorld::touching_pairs).
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
  double margin = 0.0;      ///< m, added to every pair by check_motion on top of the motion margin
  std::optional<CollisionBody> tool_body;  ///< in the tip frame (name "tool"); none = no tool body
  std::vector<CollisionBody> obstacles;    ///< the cell, world frame
  std::string urdf_dir;                    ///< folder of the URDF file: relative mesh paths start here
  std::vector<std::string> package_dirs;   ///< where package://PKG/path is looked up (DIR/PKG/path, or DIR/path if DIR is PKG)
};

/// Outcome of one query at one configuration.
struct CollisionCheck {
  bool colliding = false;  ///< some pair is nearer than its threshold
  std::string body_a;      ///< the worst (or, when not colliding, nearest) pair; empty if none is within range
  std::string body_b;
  double distance = std::numeric_limits<double>::infinity();  ///< m between them; negative = penetration depth
  double threshold = 0.0;  ///< m, the least distance that pair must keep (clearance or 0, plus the margin)
};

/// The bodies of one plan: the arm's links (URDF <collision> elements, or the builtin Panda's capsules),
/// the tool body, the part (world frame) and the obstacles. Build once per plan; every query is const
/// and thread-safe. Static pairs (part, obstacles, links fixed to the base) are never checked against
/// each other.
class CollisionWorld {
 public:
  /// `part_vertices` in world (robot base) frame. Throws RobotModelError for a URDF mesh that cannot be
  /// found or read (naming the link, the file and the folders tried), InvalidInputError for a bad shape.
  CollisionWorld(const RobotModel& robot, const Vertices& part_vertices, const Faces& part_faces,
                 const CollisionOptions& options);
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  /// Is some checked pair nearer than its threshold (clearance for tool-part, else 0) plus `margin` (m)?
  /// Reports the pair with the least distance - threshold.
  CollisionCheck check(const Eigen::VectorXd& q, double margin = 0.0) const;
  /// Like check, with each pair's margin covering the motion to the neighbouring checked configurations:
  /// `motion` (rad, per joint) bounds |dq_i| to them, and a pair gets half the largest distance that motion
  /// can move a point of one body relative to the other (only the joints between them count), plus
  /// CollisionOptions::margin. What Stage B asks (check_segment, the timed-trajectory check, asks it too).
  /// `slack` (m) is added to every pair's threshold on top (Stage B's, for the resolution of check_segment).
  CollisionCheck check_motion(const Eigen::VectorXd& q, const Eigen::VectorXd& motion, double slack = 0.0) const;
  /// check_motion(q, motion, slack).colliding, sooner: stops at the first pair nearer than its threshold and
  /// reports none (Stage B's question at every configuration it tries).
  bool collides_motion(const Eigen::VectorXd& q, const Eigen::VectorXd& motion, double slack = 0.0) const;
  /// Is some configuration within `deviation` (rad, per joint) of a point of the straight joint-space segment
  /// a -> b nearer than its threshold (plus CollisionOptions::margin and `slack`, m)? check_motion at the
  /// midpoint with the margin covering the whole segment, bisected where that fails, until the half
  /// segment's sweep is below segment_resolution(): a pass is a proof, a failure may be up to that much
  /// pessimistic. Reports the worst pair where it failed (not colliding when none did).
  CollisionCheck check_segment(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& deviation,
                               double slack = 0.0) const;
  /// m: how much check_segment may over-ask at the end of its bisection; a check that keeps this much more
  /// (check_motion's slack) at every configuration of a line implies check_segment's pass along it.
  static constexpr double segment_resolution() { return 0.5e-3; }
  /// The nearest checked pair at q and its distance (unbounded search: slower than check), m.
  CollisionCheck closest(const Eigen::VectorXd& q) const;
  /// Upper bound (m) on how far any point of a moving body travels on the straight joint-space segment a -> b.
  double sweep_bound(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;
  /// The largest pair margin check_motion uses for a step of `joint_step` (rad) in every joint, m.
  double stride_margin(double joint_step) const;
  /// Names of the bodies, arm links first (a link with several shapes has one body per shape: LINK, LINK#1, ...).
  std::vector<std::string> body_names() const;
  /// The pairs checked, by body name.
  std::vector<std::pair<std::string, std::string>> checked_pairs() const;
  /// Self pairs of a URDF arm left unchecked because they collide at nearly every configuration (in 95 % or
  /// more of 400 spread samples, as MoveIt's setup assistant decides), by body name; empty for the builtin Panda.
  std::vector<std::pair<std::string, std::string>> touching_pairs() const;
  /// The link (or "tool", "part", an obstacle's name) a body belongs to.
  const std::string& owner_of(const std::string& body) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The builtin Panda's collision capsules (franka_description's published self-collision model),
/// by link name, link frame; empty for another robot.
std::vector<std::pair<std::string, CollisionBody>> builtin_collision_bodies(const RobotModel& robot);

/// The builtin Panda's link pairs never checked: MoveIt's panda_moveit_config SRDF lists them as
/// adjacent or never in collision; empty for another robot.
std::vector<std::pair<std::string, std::string>> builtin_allowed_pairs(const RobotModel& robot);

/// The arm's collision bodies from the URDF's <collision> elements, each with the link it belongs to,
/// meshes read from disk (STL, OBJ, OFF, PLY) and resolved against `urdf_dir` and `package_dirs`.
/// Links moved by joints outside the base-tip chain are left out.
std::vector<std::pair<std::string, CollisionBody>> urdf_collision_bodies(const RobotModel& robot,
                                                                         const std::string& urdf_dir,
                                                                         const std::vector<std::string>& package_dirs);

/// Resolves a URDF mesh filename (package://PKG/path, file://path, absolute or relative) to an existing
/// file; throws RobotModelError naming `uri` and every path tried.
std::string resolve_mesh_path(const std::string& uri, const std::string& urdf_dir,
                              const std::vector<std::string>& package_dirs);

}  // namespace freecover
