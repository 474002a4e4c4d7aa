// The collision world on its own: the builtin Panda's capsules, self-collision, URDF shapes and mesh paths.
#include "feasibility/plate_scene.hpp"
#include "robot/robot_test_util.hpp"

#include <freecover/collision/collision_world.hpp>
#include <freecover/error.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <sstream>

namespace freecover {
namespace {

using test::kPi;
using test::ready_configuration;
namespace fs = std::filesystem;

const Vertices kNoVertices(0, 3);
const Faces kNoFaces(0, 3);

CollisionOptions self_only() {
  CollisionOptions o;
  o.clearance = 0.0;
  return o;
}

TEST(CollisionWorld, TheReadyPandaIsFreeAndAFoldedOneHitsItself) {
  const RobotModel panda = RobotModel::builtin("panda");
  const CollisionWorld world(panda, kNoVertices, kNoFaces, self_only());
  EXPECT_EQ(world.body_names().size(), 10u);  // franka_description's ten capsules
  EXPECT_FALSE(world.check(ready_configuration()).colliding);
  // Leaning forward with the elbow folded to its limit: the wrist comes back onto the shoulder column.
  Eigen::VectorXd folded(7);
  folded << 0.0, 1.5, 0.0, -3.0, 0.0, 0.0, 0.0;
  const CollisionCheck c = world.check(folded);
  ASSERT_TRUE(c.colliding);
  EXPECT_LT(c.distance, 0.0);
  EXPECT_NE(world.owner_of(c.body_a), world.owner_of(c.body_b));
  // Adjacent links are never a checked pair; the same fold without self-collision checking is free.
  // Adjacent links, and the pairs MoveIt's Panda SRDF marks as never colliding, are not checked.
  for (const auto& [a, b] : world.checked_pairs()) {
    EXPECT_FALSE(world.owner_of(a) == "panda_link3" && world.owner_of(b) == "panda_link4") << a << " " << b;
    EXPECT_FALSE(world.owner_of(a) == "panda_link1" && world.owner_of(b) == "panda_link3") << a << " " << b;
  }
  CollisionOptions no_self = self_only();
  no_self.self = false;
  EXPECT_FALSE(CollisionWorld(panda, kNoVertices, kNoFaces, no_self).check(folded).colliding);
  // An allowed pair is not checked either.
  CollisionOptions allowed = self_only();
  allowed.allowed_pairs.emplace_back(world.owner_of(c.body_a), world.owner_of(c.body_b));
  const CollisionCheck after = CollisionWorld(panda, kNoVertices, kNoFaces, allowed).check(folded);
  EXPECT_FALSE(after.colliding && after.body_a == c.body_a && after.body_b == c.body_b);
}

TEST(CollisionWorld, ClosestReportsTheDistanceToABoxAndCheckAppliesTheMargin) {
  const RobotModel panda = RobotModel::builtin("panda");
  CollisionOptions o = self_only();
  o.self = false;
  // A wall at x = 0.9: the flange of the ready pose is at x ~ 0.31, so the wall is far from everything.
  CollisionBody wall{"wall", CollisionShape::make_box({0.02, 2.0, 2.0}), Eigen::Isometry3d::Identity()};
  wall.pose.translation() = Eigen::Vector3d(0.9, 0, 0.5);
  o.obstacles.push_back(wall);
  const CollisionWorld world(panda, kNoVertices, kNoFaces, o);
  const Eigen::VectorXd q = ready_configuration();
  const CollisionCheck near = world.closest(q);
  EXPECT_EQ(near.body_b, "wall");
  ASSERT_GT(near.distance, 0.1);
  EXPECT_FALSE(world.check(q).colliding);
  EXPECT_FALSE(world.check(q, near.distance - 1e-3).colliding);
  const CollisionCheck within = world.check(q, near.distance + 1e-3);
  EXPECT_TRUE(within.colliding);
  EXPECT_EQ(within.body_a, near.body_a);
  EXPECT_NEAR(within.distance, near.distance, 1e-6);
}

TEST(CollisionWorld, TheToolKeepsTheClearanceFromThePart) {
  const RobotModel panda = RobotModel::builtin("panda");
  const Eigen::VectorXd q = ready_configuration();
  const Eigen::Vector3d tip = panda.fk(q).translation();  // the flange points straight down here
  CollisionOptions o = self_only();
  o.self = false;
  o.clearance = 0.01;
  o.tool_body = CollisionBody{"tool", CollisionShape::make_cylinder(0.02, 0.10), Eigen::Isometry3d::Identity()};
  o.tool_body->pose.translation() = Eigen::Vector3d(0, 0, 0.05);  // from the flange 0.10 m along its z
  for (const double gap : {0.015, 0.005}) {  // plate below the tool's end: 15 mm, then 5 mm
    Vertices v;
    Faces f;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = tip - Eigen::Vector3d(0.1, 0, 0.10 + gap);
    test::plate_mesh(pose, 0.2, 0.2, 4, 4, v, f);
    const CollisionWorld world(panda, v, f, o);
    const CollisionCheck c = world.check(q);
    EXPECT_EQ(c.colliding, gap < 0.01) << gap;
    if (c.colliding) {
      EXPECT_EQ(c.body_a, "tool");
      EXPECT_EQ(c.body_b, "part");
      EXPECT_NEAR(c.distance, gap, 1e-4);
      EXPECT_DOUBLE_EQ(c.threshold, 0.01);
    }
  }
}

TEST(CollisionWorld, AStandUnderTheBaseIsTheMountNotACollision) {
  const RobotModel panda = RobotModel::builtin("panda");
  CollisionOptions o = self_only();
  CollisionBody table{"table", CollisionShape::make_box({1.2, 0.8, 0.05}), Eigen::Isometry3d::Identity()};
  table.pose.translation() = Eigen::Vector3d(0.5, 0, -0.025);  // top at z = 0, under the base
  o.obstacles.push_back(table);
  const CollisionWorld world(panda, kNoVertices, kNoFaces, o);
  EXPECT_FALSE(world.check(ready_configuration()).colliding);
  // Reaching down through the table top is a collision with the table.
  Eigen::VectorXd down(7);
  down << 0.25, 1.33, 0.05, -1.38, 1.65, 2.41, 1.02;
  const CollisionCheck c = world.check(down);
  ASSERT_TRUE(c.colliding);
  EXPECT_EQ(c.body_b, "table");
  EXPECT_EQ(world.owner_of(c.body_a).rfind("panda_link", 0), 0u) << c.body_a;
}

TEST(CollisionWorld, TheStrideMarginBoundsHowFarAnyBodyPointMoves) {
  const RobotModel panda = RobotModel::builtin("panda");
  const CollisionWorld world(panda, kNoVertices, kNoFaces, self_only());
  const double step = 0.5 * kPi / 180;
  // A point's displacement for a step in every joint is at most sweep_bound; sample the capsules' ends.
  const Eigen::VectorXd q = ready_configuration();
  const Eigen::VectorXd dq = Eigen::VectorXd::Constant(7, step);
  const double bound = world.sweep_bound(q, q + dq);
  EXPECT_LE(world.stride_margin(step), 0.5 * bound + 1e-12);
  const auto a = panda.joint_frames(q), b = panda.joint_frames(q + dq);
  for (size_t k = 0; k < a.size(); ++k)
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0.2), Eigen::Vector3d(0.1, 0, -0.3)})
      EXPECT_LE(((b[k] * p) - (a[k] * p)).norm(), bound) << k;
  EXPECT_LT(world.stride_margin(step), 0.05);  // a useful margin, not a wall of padding
  // With Stage B's per-pair margins the ready pose is free; collision.margin adds to every pair.
  const CollisionCheck nearest = world.closest(q);
  EXPECT_FALSE(world.check_motion(q, dq).colliding);
  CollisionOptions padded = self_only();
  padded.margin = nearest.distance;
  EXPECT_TRUE(CollisionWorld(panda, kNoVertices, kNoFaces, padded).check_motion(q, dq).colliding);
}

// The arm swings through a thin wall between two configurations that are both clear of it: a check at the
// two ends alone misses it, check_segment finds it; with the wall out of the swing's reach it passes, and a
// pass is a proof (no configuration sampled densely along the segment collides).
TEST(CollisionWorld, CheckSegmentFindsALinkThatPassesAWallBetweenTwoCheckedConfigurations) {
  const RobotModel panda = RobotModel::builtin("panda");
  CollisionOptions o = self_only();
  o.self = false;
  Eigen::VectorXd a = ready_configuration(), b = ready_configuration();
  a[0] = -0.8;  // the arm turned to either side of the plane y = 0, which the ready pose lies in
  b[0] = 0.8;
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(7);
  for (const double x : {0.3, 1.5}) {  // wall from x to x + 0.6 m: across the swing, then beyond the reach
    CollisionBody wall{"wall", CollisionShape::make_box({0.6, 0.004, 1.5}), Eigen::Isometry3d::Identity()};
    wall.pose.translation() = Eigen::Vector3d(x + 0.3, 0, 0.75);
    o.obstacles = {wall};
    const CollisionWorld world(panda, kNoVertices, kNoFaces, o);
    ASSERT_FALSE(world.check(a).colliding);
    ASSERT_FALSE(world.check(b).colliding);
    bool hit = false;
    for (int i = 0; i <= 1000; ++i) hit = hit || world.check(a + (b - a) * (i / 1000.0)).colliding;
    const CollisionCheck c = world.check_segment(a, b, none);
    EXPECT_EQ(c.colliding, x < 1.0) << x;
    EXPECT_EQ(hit, x < 1.0) << x;  // the swing really hits the wall, or really clears it
    if (c.colliding) EXPECT_EQ(c.body_b, "wall");
  }
}

// Stage B's margins come from the motion between its checked configurations: a small step asks less than a
// whole lattice step in every joint, and a configuration that passes with a step's margin passes the
// segment check for that step around it.
TEST(CollisionWorld, TheMotionMarginGrowsWithTheStepAndCoversTheSegmentAroundIt) {
  const RobotModel panda = RobotModel::builtin("panda");
  CollisionOptions o = self_only();
  o.self = false;
  const Eigen::VectorXd q = ready_configuration();
  CollisionBody wall{"wall", CollisionShape::make_box({0.02, 2.0, 2.0}), Eigen::Isometry3d::Identity()};
  wall.pose.translation() = Eigen::Vector3d(0.9, 0, 0.5);
  o.obstacles = {wall};
  const double far = CollisionWorld(panda, kNoVertices, kNoFaces, o).closest(q).distance;
  o.obstacles.front().pose.translation().x() -= far - 0.004;  // the arm's nearest point 4 mm from the wall
  const CollisionWorld world(panda, kNoVertices, kNoFaces, o);
  ASSERT_NEAR(world.closest(q).distance, 0.004, 1e-6);
  const Eigen::VectorXd lattice = Eigen::VectorXd::Constant(7, 0.5 * kPi / 180), small = 0.05 * lattice;
  EXPECT_TRUE(world.check_motion(q, lattice).colliding);  // a lattice step in every joint can close 4 mm
  ASSERT_FALSE(world.check_motion(q, small).colliding);   // a twentieth of it cannot
  EXPECT_FALSE(world.check_segment(q - 0.5 * small, q + 0.5 * small, Eigen::VectorXd::Zero(7)).colliding);
  EXPECT_TRUE(world.check_segment(q - 0.5 * lattice, q + 0.5 * lattice, Eigen::VectorXd::Constant(7, 0.02)).colliding);
}

// check() answers most pairs from the capsules around the bodies and runs FCL's distance search only for the
// rest; it must agree with the full distances of closest() for every kind of body: capsules, the tool's
// cylinder, a box, a mesh obstacle and the part.
TEST(CollisionWorld, CheckAgreesWithTheFullDistanceSearch) {
  const RobotModel panda = RobotModel::builtin("panda");
  Vertices v;
  Faces f;
  Eigen::Isometry3d plate = Eigen::Isometry3d::Identity();
  plate.translation() = Eigen::Vector3d(0.3, -0.3, 0.1);
  test::plate_mesh(plate, 0.4, 0.6, 6, 6, v, f);
  CollisionOptions o;
  o.tool_body = CollisionBody{"tool", CollisionShape::make_cylinder(0.02, 0.10), Eigen::Isometry3d::Identity()};
  o.tool_body->pose.translation() = Eigen::Vector3d(0, 0, 0.05);
  CollisionBody box{"box", CollisionShape::make_box({0.1, 0.3, 0.2}), Eigen::Isometry3d::Identity()};
  box.pose = Eigen::Translation3d(0.0, 0.5, 0.5) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX());
  Vertices wall_v;
  Faces wall_f;
  test::plate_mesh(Eigen::Translation3d(-0.5, -0.3, 0.2) * Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()), 0.5, 0.6, 3, 3,
                   wall_v, wall_f);
  o.obstacles = {box, CollisionBody{"wall", CollisionShape::make_mesh(wall_v, wall_f), Eigen::Isometry3d::Identity()}};
  const CollisionWorld world(panda, v, f, o);
  std::mt19937 rng(5);
  int colliding = 0, free = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = test::random_configuration(panda, rng);
    const CollisionCheck nearest = world.closest(q);
    for (const double margin : {0.0, 0.03}) {
      const double excess = nearest.distance - nearest.threshold - margin;  // < 0: some pair is too near
      if (std::abs(excess) < 1e-6) continue;  // on the boundary either answer is right
      const CollisionCheck c = world.check(q, margin);
      EXPECT_EQ(c.colliding, excess < 0) << k << " " << margin << " " << nearest.body_a << " " << nearest.body_b;
      (c.colliding ? colliding : free)++;
      if (!c.colliding) continue;
      // One bounded search gives the verdict and the distance: the worst pair is the nearest one, at its full
      // distance (to FCL's GJK tolerance, 1e-6 m, where FCL measures the pair).
      EXPECT_EQ(c.body_a + " " + c.body_b, nearest.body_a + " " + nearest.body_b) << k << " " << margin;
      EXPECT_NEAR(c.distance, nearest.distance, 1e-6) << k << " " << margin << " " << c.body_a << " " << c.body_b;
      // check_segment of a segment of no length asks check_motion's question at that point and reports alike.
      const Eigen::VectorXd off = Eigen::VectorXd::Constant(panda.dof(), 0.01);
      const CollisionCheck s = world.check_segment(q, q, off), m = world.check_motion(q, 2 * off);
      EXPECT_EQ(s.colliding, m.colliding) << k;
      EXPECT_EQ(s.body_a + " " + s.body_b, m.body_a + " " + m.body_b) << k;
      EXPECT_EQ(s.distance, m.distance) << k;
    }
    const Eigen::VectorXd motion = Eigen::VectorXd::Constant(panda.dof(), 0.02);  // Stage B's question, sooner
    EXPECT_EQ(world.collides_motion(q, motion), world.check_motion(q, motion).colliding) << k;
  }
  EXPECT_GT(colliding, 50);  // both answers are exercised
  EXPECT_GT(free, 50);
}

/// The third-party Panda URDF with the collision model example-robot-data ships (panda_collision.urdf):
/// franka_description's capsules grown by a safety distance, each written as a cylinder and two spheres.
std::string panda_with_grown_capsules(double safety) {
  std::ifstream in(std::string(FREECOVER_SOURCE_DIR) + "/tests/data/robots/panda_third_party.urdf");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex("<collision>.*?</collision>"), "");
  const auto origin = [](const Eigen::Isometry3d& pose) {
    const Eigen::Vector3d ypr = pose.linear().eulerAngles(2, 1, 0);
    std::ostringstream out;
    out << "<origin xyz=\"" << pose.translation().transpose() << "\" rpy=\"" << ypr[2] << " " << ypr[1] << " " << ypr[0] << "\"/>";
    return out.str();
  };
  for (const auto& [link, body] : builtin_collision_bodies(RobotModel::builtin("panda"))) {
    const double r = body.shape.radius + safety, half = 0.5 * body.shape.length;
    std::ostringstream xml;
    xml << "<collision>" << origin(body.pose) << "<geometry><cylinder radius=\"" << r << "\" length=\"" << 2 * half
        << "\"/></geometry></collision>";
    for (const double end : {-half, half})
      xml << "<collision>" << origin(body.pose * Eigen::Translation3d(0, 0, end)) << "<geometry><sphere radius=\"" << r
          << "\"/></geometry></collision>";
    const std::string tag = "<link name=\"" + link + "\">";
    const std::size_t at = text.find(tag);
    text.insert(at + tag.size(), xml.str());
  }
  return text;
}

// Grown by 30 mm (example-robot-data's panda_collision.urdf), shapes two joints apart overlap at every
// configuration: panda_link1's top sphere (0.05 m below the shoulder centre) and panda_link3's lower one
// (0.096 m out along the upper arm) are at most 0.146 m apart, less than their radii's sum, 0.18 m. Such a
// pair is found and left out (the builtin Panda's MoveIt list has it too); a real self-collision is still reported.
TEST(CollisionWorld, AUrdfArmsAlwaysTouchingPairsAreLeftOutAndTheOthersStillChecked) {
  const RobotModel robot = RobotModel::from_urdf_string(panda_with_grown_capsules(0.03), "panda_link0", "panda_link8");
  const CollisionWorld world(robot, kNoVertices, kNoFaces, self_only());
  const auto touching = world.touching_pairs();
  EXPECT_EQ(std::count(touching.begin(), touching.end(), std::make_pair<std::string, std::string>("panda_link1#2", "panda_link3#1")), 1);
  for (const auto& [a, b] : touching) {  // every one two or more joints apart, none of the arm's far ends
    EXPECT_NE(world.owner_of(a), "panda_link7") << a << " " << b;
    EXPECT_NE(world.owner_of(b), "panda_link7") << a << " " << b;
  }
  const auto checked = world.checked_pairs();
  for (const auto& pair : touching) EXPECT_EQ(std::count(checked.begin(), checked.end(), pair), 0) << pair.first;
  // The ready pose is free; folded onto itself the arm still collides, in a pair that does not always touch.
  const CollisionCheck ready = world.check(ready_configuration());
  EXPECT_FALSE(ready.colliding) << ready.body_a << " " << ready.body_b;
  Eigen::VectorXd folded(7);
  folded << 0.0, 1.5, 0.0, -3.0, 0.0, 0.0, 0.0;
  const CollisionCheck c = world.check(folded);
  ASSERT_TRUE(c.colliding);
  EXPECT_EQ(std::count(touching.begin(), touching.end(), std::make_pair(c.body_a, c.body_b)), 0);
  // The builtin Panda keeps MoveIt's list and computes none.
  EXPECT_TRUE(CollisionWorld(RobotModel::builtin("panda"), kNoVertices, kNoFaces, self_only()).touching_pairs().empty());
}

/// A folder holding pkg/meshes/cube.stl (a 0.1 m cube) and pkg/urdf/robot.urdf using it twice.
struct MeshPackage {
  fs::path root = fs::temp_directory_path() / ("freecover_collision_" + std::to_string(::getpid()));
  MeshPackage() {
    fs::create_directories(root / "pkg" / "meshes");
    fs::create_directories(root / "pkg" / "urdf");
    std::ofstream stl(root / "pkg" / "meshes" / "cube.stl");
    stl << "solid cube\n";
    const double c[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const int t[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    for (const auto& tri : t) {
      stl << "facet normal 0 0 0\nouter loop\n";
      for (int k : tri) stl << "vertex " << 0.1 * c[k][0] << " " << 0.1 * c[k][1] << " " << 0.1 * c[k][2] << "\n";
      stl << "endloop\nendfacet\n";
    }
    stl << "endsolid cube\n";
  }
  ~MeshPackage() { fs::remove_all(root); }
  std::string urdf(const std::string& mesh_a, const std::string& mesh_b) const {
    return R"(<robot name="two"><link name="base"><collision><geometry><box size="0.4 0.4 0.1"/></geometry></collision></link>
<link name="arm"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
<collision><geometry><mesh filename=")" + mesh_a + R"("/></geometry></collision></link>
<link name="hand"><collision><geometry><mesh filename=")" + mesh_b + R"(" scale="2 2 2"/></geometry></collision>
<collision><origin xyz="0 0 0.45"/><geometry><sphere radius="0.06"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
<joint name="j2" type="revolute"><parent link="arm"/><child link="hand"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
<limit lower="-3" upper="3" velocity="1" effort="1"/></joint></robot>)";
  }
};

TEST(CollisionWorld, UrdfShapesAndMeshPathsResolveFromPackageAndRelativeNames) {
  const MeshPackage pkg;
  const std::string urdf_dir = (pkg.root / "pkg" / "urdf").string();
  const RobotModel robot = RobotModel::from_urdf_string(pkg.urdf("package://pkg/meshes/cube.stl", "../meshes/cube.stl"), "base", "hand");
  // package:// found through robot.package_dirs (DIR/PKG/...), the relative path from the URDF's folder.
  const auto bodies = urdf_collision_bodies(robot, urdf_dir, {pkg.root.string()});
  ASSERT_EQ(bodies.size(), 5u);
  int meshes = 0;
  for (const auto& [link, body] : bodies)
    if (body.shape.kind == CollisionShape::Kind::Mesh) {
      ++meshes;
      EXPECT_EQ(body.shape.faces.rows(), 12);
      const double size = body.shape.vertices.col(0).maxCoeff() - body.shape.vertices.col(0).minCoeff();
      EXPECT_NEAR(size, link == "hand" ? 0.2 : 0.1, 1e-6) << link;  // the hand's scale="2 2 2"
    }
  EXPECT_EQ(meshes, 2);
  EXPECT_EQ(resolve_mesh_path("package://pkg/meshes/cube.stl", "", {(pkg.root / "pkg").string()}),
            (pkg.root / "pkg" / "meshes" / "cube.stl").string());  // a package_dirs entry that is the package
  EXPECT_EQ(resolve_mesh_path("package://pkg/meshes/cube.stl", urdf_dir, {}),
            (pkg.root / "pkg" / "meshes" / "cube.stl").string());  // the URDF inside its package
  // A world from them: every body is there; the arm folded onto the base collides, upright it does not.
  CollisionOptions o = self_only();
  o.urdf_dir = urdf_dir;
  o.package_dirs = {pkg.root.string()};
  const CollisionWorld world(robot, kNoVertices, kNoFaces, o);
  EXPECT_EQ(world.body_names().size(), 5u);
  EXPECT_FALSE(world.check(Eigen::Vector2d(0, 0)).colliding);
  const CollisionCheck folded = world.check(Eigen::Vector2d(0, 2.9));
  ASSERT_TRUE(folded.colliding);
  EXPECT_EQ(world.owner_of(folded.body_b) == "base" || world.owner_of(folded.body_a) == "base", true);
}

TEST(CollisionWorld, AMissingMeshNamesTheLinkTheUriAndThePathsTried) {
  const MeshPackage pkg;
  const RobotModel robot = RobotModel::from_urdf_string(pkg.urdf("package://other/meshes/cube.stl", "cube.stl"), "base", "hand");
  try {
    urdf_collision_bodies(robot, (pkg.root / "pkg" / "urdf").string(), {pkg.root.string()});
    FAIL() << "no error";
  } catch (const RobotModelError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("link 'arm'"), std::string::npos) << m;
    EXPECT_NE(m.find("package://other/meshes/cube.stl"), std::string::npos) << m;
    EXPECT_NE(m.find((pkg.root / "other" / "meshes" / "cube.stl").string()), std::string::npos) << m;
  }
}

TEST(CollisionWorld, UnknownAllowedPairNamesAndDuplicateObstaclesAreErrors) {
  const RobotModel panda = RobotModel::builtin("panda");
  CollisionOptions o = self_only();
  o.allowed_pairs.emplace_back("panda_link2", "no_such_link");
  EXPECT_THROW(CollisionWorld(panda, kNoVertices, kNoFaces, o), InvalidInputError);
  CollisionOptions twice = self_only();
  const CollisionBody box{"box", CollisionShape::make_box({0.1, 0.1, 0.1}), Eigen::Isometry3d::Identity()};
  twice.obstacles = {box, box};
  EXPECT_THROW(CollisionWorld(panda, kNoVertices, kNoFaces, twice), InvalidInputError);
}

}  // namespace
}  // namespace freecover
