#include "planner/planner_scene.hpp"

#include <freecover/config_io.hpp>

#include <gtest/gtest.h>

namespace freecover::test {
namespace {

PlannerConfig unusual_config() {
  PlannerConfig c = plate_job(0.4, 0.1).config;
  c.task.offset = 0.0812345678901234;
  c.task.max_angle = 0.1;
  c.pattern.kind = PatternKind::DualSpiral;
  c.pattern.direction = 0.3;
  c.feasibility.variant = SearchVariant::Paper;
  c.feasibility.seed = 12345678901234ULL;
  c.path.roll = ToolRoll::TravelDirection;
  c.tool_side = ToolSide::Flip;
  c.mesh_pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.allow_uncovered = true;
  c.spray.overshoot = 0.0123456789;
  return c;
}

TEST(ConfigIo, TextRoundTripsExactly) {
  const PlannerConfig c = unusual_config();
  const std::string text = config_to_text(c);
  const PlannerConfig back = config_from_text(text);
  EXPECT_EQ(config_to_text(back), text);
  EXPECT_EQ(back.task.offset, c.task.offset);  // bit for bit
  EXPECT_EQ(back.mesh_pose.matrix(), c.mesh_pose.matrix());
  EXPECT_EQ(back.pattern.kind, PatternKind::DualSpiral);
  EXPECT_EQ(back.feasibility.seed, c.feasibility.seed);
  EXPECT_EQ(back.robot.builtin_name(), "panda");
  EXPECT_TRUE(back.allow_uncovered);
  EXPECT_EQ(back.spray.overshoot, c.spray.overshoot);
}

TEST(ConfigIo, AUrdfRobotAndChangedLimitsRoundTrip) {
  PlannerConfig c = unusual_config();
  const RobotModel panda = RobotModel::builtin("panda");
  c.robot = RobotModel::from_urdf_string(panda.urdf(), "panda_link0", "panda_link8");
  JointLimits limits = panda.limits();
  limits.velocity *= 0.5;
  c.robot.set_limits(limits);
  const PlannerConfig back = config_from_text(config_to_text(c));
  EXPECT_TRUE(back.robot.builtin_name().empty());
  EXPECT_EQ(back.robot.limits().velocity, limits.velocity);
  EXPECT_EQ(back.robot.limits().jerk, limits.jerk);
  const Eigen::VectorXd q = ready_configuration();
  EXPECT_TRUE(back.robot.fk(q).isApprox(panda.fk(q), 1e-15));
}

TEST(ConfigIo, ErrorsNameTheSourceLineAndKey) {
  std::string text = config_to_text(unusual_config());
  const std::string good = text;
  text.replace(text.find("task.offset "), 11, "task.ofset ");
  try {
    config_from_text(text, "cell.txt");
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cell.txt:"), std::string::npos) << what;
    EXPECT_NE(what.find("task.ofset: unknown key"), std::string::npos) << what;
  }
  text = good;
  text.replace(text.find("du "), 3, "du x");
  EXPECT_THROW(config_from_text(text), InvalidInputError);
  EXPECT_THROW(config_from_text("not a config\n"), InvalidInputError);
  EXPECT_THROW(load_config("/nonexistent/planner_config.txt"), InvalidInputError);
}

}  // namespace
}  // namespace freecover::test
