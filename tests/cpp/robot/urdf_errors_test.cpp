// URDF errors: one line naming the joint or link at fault, urdfdom's own words inside it, nothing on
// stderr; left-over xacro is caught before urdfdom reads "${d1}" as a number.
#include <freecover/error.hpp>
#include <freecover/robot/robot_model.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace freecover {
namespace {

std::string panda_urdf() {
  std::ifstream in(std::string(FREECOVER_SOURCE_DIR) + "/data/robots/panda.urdf");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string replaced(std::string text, const std::string& what, const std::string& with) {
  const size_t at = text.find(what);
  EXPECT_NE(at, std::string::npos) << what;
  return text.replace(at, what.size(), with);
}

// The message of the RobotModelError that loading `xml` raises; stderr must stay silent.
std::string error_of(const std::string& xml, const std::string& tip = "panda_link8") {
  testing::internal::CaptureStderr();
  std::string message;
  try {
    RobotModel::from_urdf_string(xml, "panda_link0", tip);
    ADD_FAILURE() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    message = e.what();
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

void expect_contains(const std::string& message, const std::vector<std::string>& fragments) {
  for (const std::string& fragment : fragments)
    EXPECT_NE(message.find(fragment), std::string::npos) << message << "\n  lacks: " << fragment;
}

const std::string kJoint1Limit = R"(<limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/>)";

TEST(UrdfErrors, RevoluteJointWithoutLimitNamesTheJointInUrdfdomsWords) {
  expect_contains(error_of(replaced(panda_urdf(), kJoint1Limit, "")),
                  {"[panda_joint1]", "does not specify limits"});
}

TEST(UrdfErrors, ContinuousJointWithoutVelocityLimitIsAnError) {
  const std::string continuous = replaced(panda_urdf(), R"(name="panda_joint1" type="revolute")",
                                          R"(name="panda_joint1" type="continuous")");
  expect_contains(error_of(replaced(continuous, kJoint1Limit, "")), {"'panda_joint1' (continuous)", "no <limit>"});
  expect_contains(error_of(replaced(continuous, kJoint1Limit, R"(<limit effort="87" velocity="0"/>)")),
                  {"'panda_joint1' (continuous)", "no velocity limit"});
  // With one, the joint has no position limits and the documented default rates.
  const RobotModel robot = RobotModel::from_urdf_string(
      replaced(continuous, kJoint1Limit, R"(<limit effort="87" velocity="2"/>)"), "panda_link0", "panda_link8");
  EXPECT_TRUE(std::isinf(robot.limits().upper[0]));
  EXPECT_DOUBLE_EQ(robot.limits().acceleration[0], 2 * kDefaultAccelerationPerVelocity);
}

TEST(UrdfErrors, RevoluteJointWithZeroVelocityOrNoRangeIsAnError) {
  expect_contains(error_of(replaced(panda_urdf(), R"(velocity="2.1750")", R"(velocity="0")")),
                  {"'panda_joint1' (revolute)", "no velocity limit"});
  expect_contains(error_of(replaced(panda_urdf(), kJoint1Limit, R"(<limit velocity="2" effort="87"/>)")),
                  {"'panda_joint1' (revolute)", "cannot move", "make it fixed"});
}

TEST(UrdfErrors, TextThatIsNotXml) {
  expect_contains(error_of("hello, this is not a robot\n"), {"URDF is invalid", "not XML", "it starts with 'hello, this is not a'"});
}

TEST(UrdfErrors, TruncatedXml) {
  const std::string urdf = panda_urdf();
  expect_contains(error_of(urdf.substr(0, urdf.size() / 2)), {"URDF is invalid", "truncated"});
}

TEST(UrdfErrors, DuplicateLink) {
  expect_contains(error_of(replaced(panda_urdf(), R"(<link name="panda_link3"/>)",
                                    R"(<link name="panda_link2"/><link name="panda_link3"/>)")),
                  {"'panda_link2'", "not unique"});
}

TEST(UrdfErrors, TwoRoots) {
  expect_contains(error_of(replaced(panda_urdf(), "</robot>", R"(<link name="stray"/></robot>)")),
                  {"Two root links", "[panda_link0]", "[stray]"});
}

TEST(UrdfErrors, UnexpandedXacroInANumberOrANameOrAnInclude) {
  const std::string hint = "looks like an unexpanded xacro: run xacro first";
  expect_contains(error_of(replaced(panda_urdf(), R"(xyz="0 0 0.333")", R"(xyz="0 0 ${d1}")")),
                  {"(joint 'panda_joint1')", "'${d1}'", hint});
  expect_contains(error_of(replaced(panda_urdf(), R"(lower="-2.8973")", R"(lower="${-limit}")")),
                  {"joint 'panda_joint1'", hint});
  const std::string prefixed = replaced(replaced(panda_urdf(), R"(<link name="panda_link8"/>)",
                                                 R"(<link name="${prefix}panda_link8"/>)"),
                                        R"(<child link="panda_link8"/>)", R"(<child link="${prefix}panda_link8"/>)");
  expect_contains(error_of(prefixed), {"(link '${prefix}panda_link8')", "'${prefix}'", hint});
  expect_contains(error_of(replaced(panda_urdf(), "</robot>", R"(<xacro:include filename="hand.xacro"/></robot>)")),
                  {"'<xacro:include filename=\"hand.xacro\"/>'", hint});
  // The same text inside a comment is not an error.
  const std::string commented = replaced(panda_urdf(), "</robot>", "<!-- ${d1} <xacro:include/> --></robot>");
  EXPECT_EQ(RobotModel::from_urdf_string(commented, "panda_link0", "panda_link8").dof(), 7);
}

TEST(UrdfErrors, UnknownBaseOrTipLinkListsTheNearestNames) {
  expect_contains(error_of(panda_urdf(), "panda_link_8"), {"'panda_link_8' (tip_link)", "nearest: panda_link8"});
  try {
    RobotModel::from_urdf_string(panda_urdf(), "base_link", "panda_link8");
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    expect_contains(e.what(), {"'base_link' (base_link)", "nearest: "});
  }
}

TEST(UrdfErrors, FileErrorsNameTheFile) {
  const std::string path = testing::TempDir() + "/two_roots.urdf";
  std::ofstream(path) << replaced(panda_urdf(), "</robot>", R"(<link name="stray"/></robot>)");
  try {
    RobotModel::from_urdf_file(path, "panda_link0", "panda_link8");
    FAIL() << "expected RobotModelError";
  } catch (const RobotModelError& e) {
    expect_contains(e.what(), {"URDF file '" + path + "'", "[stray]"});
  }
}

}  // namespace
}  // namespace freecover
