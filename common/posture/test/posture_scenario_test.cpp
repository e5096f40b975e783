// Scenario parsing: the shipped files load, and bad input is refused with the file and key named.
#include <gtest/gtest.h>
#include <toro/posture/scenario.hpp>
#include <toro/testing/errors.hpp>
#include <toro/testing/files.hpp>

#include <cmath>
#include <string>

namespace {

namespace core = toro::core;
using toro::posture::Scenario;
using toro::posture::ScenarioError;

const std::string kDir = TORO_POSTURE_SCENARIO_DIR;
constexpr double kDeg = M_PI / 180.0;

const char* kValid = R"(name: test
feet:
  - frame: r_sole
    position: [0.0, -0.11295, 0.0]
  - frame: l_sole
    position: [0.0, 0.11295, 0.0]
com:
  position: [0.1, 0.0, 0.8]
hands:
  - frame: r_hand_contact
    position: [0.5, -0.3, 1.0]
nominal:
  base_rpy_deg: [0, 10, 0]
  joints_deg:
    waist_yaw: 5
  symmetric_joints_deg:
    knee: 30
  weights:
    waist_yaw: 10
solver:
  max_iterations: 50
)";

// The valid document with the first occurrence of `from` replaced.
std::string edit(const std::string& from, const std::string& to) {
  return toro::testing::replacedOnce(kValid, from, to);
}

// The message of the ScenarioError thrown by parsing `text` (empty if none).
std::string errorOf(const std::string& text) {
  return toro::testing::errorMessageOf<ScenarioError>([&] { core::parseConfig<Scenario>(text, "bad.yaml"); });
}

}  // namespace

TEST(posture_scenario, ValidDocumentIsReadWithUnits) {
  const Scenario s = core::parseConfig<Scenario>(kValid, "valid.yaml");
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.source, "valid.yaml");
  ASSERT_EQ(s.feet.size(), 2u);
  EXPECT_EQ(s.feet[1].frame, "l_sole");
  EXPECT_DOUBLE_EQ(s.feet[1].position.y(), 0.11295);
  EXPECT_DOUBLE_EQ(s.com.z(), 0.8);
  EXPECT_TRUE(s.com_axes[0] && s.com_axes[1] && s.com_axes[2]);
  ASSERT_EQ(s.hands.size(), 1u);
  EXPECT_DOUBLE_EQ(s.hands[0].position.x(), 0.5);
  EXPECT_NEAR(s.nominal_base_rpy.y(), 10 * kDeg, 1e-12);
  // joints_deg then symmetric_joints_deg, the latter expanded to r_ and l_.
  ASSERT_EQ(s.nominal_joints.size(), 3u);
  EXPECT_EQ(s.nominal_joints[0].first, "waist_yaw");
  EXPECT_NEAR(s.nominal_joints[0].second, 5 * kDeg, 1e-12);
  EXPECT_EQ(s.nominal_joints[1].first, "r_knee");
  EXPECT_EQ(s.nominal_joints[2].first, "l_knee");
  EXPECT_NEAR(s.nominal_joints[2].second, 30 * kDeg, 1e-12);
  ASSERT_EQ(s.joint_weights.size(), 1u);
  EXPECT_DOUBLE_EQ(s.joint_weights[0].second, 10.0);
  EXPECT_EQ(s.solver.max_iterations, 50);
}

TEST(posture_scenario, ShippedScenariosLoadWithThePapersTargets) {
  const Scenario wall = core::loadConfig<Scenario>(kDir + "/wall.yaml");
  EXPECT_TRUE(wall.com.isApprox(Eigen::Vector3d(0.251, 0.0, 0.79)));
  ASSERT_EQ(wall.hands.size(), 2u);
  EXPECT_TRUE(wall.hands[0].position.isApprox(Eigen::Vector3d(0.9, -0.3, 1.0)));
  EXPECT_TRUE(wall.hands[1].position.isApprox(Eigen::Vector3d(0.9, 0.3, 1.0)));

  const Scenario chair = core::loadConfig<Scenario>(kDir + "/chair.yaml");
  EXPECT_TRUE(chair.com.isApprox(Eigen::Vector3d(-0.2, 0.0, 0.86)));
  ASSERT_EQ(chair.hands.size(), 2u);
  EXPECT_TRUE(chair.hands[0].position.isApprox(Eigen::Vector3d(-0.2, -0.35, 0.84)));

  const Scenario hw = core::loadConfig<Scenario>(kDir + "/hardware_like.yaml");
  EXPECT_TRUE(hw.com.isApprox(Eigen::Vector3d(0.18, 0.0, 0.9)));
  ASSERT_EQ(hw.hands.size(), 2u);
  EXPECT_DOUBLE_EQ(hw.hands[1].position.x(), 0.65);
  EXPECT_DOUBLE_EQ(hw.hands[1].position.y(), 0.31);

  for (const Scenario* s : {&wall, &chair, &hw}) {
    ASSERT_EQ(s->feet.size(), 2u) << s->name;
    EXPECT_TRUE(s->feet[0].position.isApprox(Eigen::Vector3d(0, -toro::posture::kHalfFeetDistance, 0)))
        << s->name;
    EXPECT_TRUE(s->feet[1].position.isApprox(Eigen::Vector3d(0, toro::posture::kHalfFeetDistance, 0)))
        << s->name;
  }
}

TEST(posture_scenario, StandYamlIsTheBuiltInStandingProblem) {
  const Scenario file = core::loadConfig<Scenario>(kDir + "/stand.yaml");
  const Scenario builtin = toro::posture::standingScenario();
  ASSERT_EQ(file.feet.size(), builtin.feet.size());
  for (std::size_t i = 0; i < file.feet.size(); ++i) {
    EXPECT_EQ(file.feet[i].frame, builtin.feet[i].frame);
    EXPECT_TRUE(file.feet[i].position.isApprox(builtin.feet[i].position));
  }
  EXPECT_EQ(file.com_axes, builtin.com_axes);
  EXPECT_FALSE(file.com_axes[2]) << "the standing CoM height is free";
  EXPECT_TRUE(file.hands.empty());
  ASSERT_EQ(file.nominal_joints.size(), builtin.nominal_joints.size());
  for (std::size_t i = 0; i < file.nominal_joints.size(); ++i) {
    EXPECT_EQ(file.nominal_joints[i].first, builtin.nominal_joints[i].first);
    EXPECT_NEAR(file.nominal_joints[i].second, builtin.nominal_joints[i].second, 1e-12);
  }
}

TEST(posture_scenario, MissingFileIsNamed) {
  toro::testing::expectErrorMentioning<ScenarioError>(
      [] { core::loadConfig<Scenario>("/nonexistent/dir/x.yaml"); }, {"/nonexistent/dir/x.yaml"});
}

struct BadCase {
  const char* what;
  std::string text;
  std::vector<std::string> must_contain;
};

TEST(posture_scenario, BadInputIsRefusedNamingFileAndKey) {
  const std::vector<BadCase> cases = {
      {"yaml syntax", "name: [unclosed\n", {"bad.yaml", "syntax"}},
      {"not a map", "- 1\n- 2\n", {"bad.yaml", "mapping"}},
      {"missing name", edit("name: test\n", ""), {"bad.yaml", "name", "missing"}},
      {"missing feet", edit("feet:", "fleet:"), {"bad.yaml", "fleet", "unknown key"}},
      {"unknown top key", std::string(kValid) + "extra: 1\n", {"bad.yaml", "extra", "unknown key"}},
      {"typo in nominal", edit("joints_deg:", "joint_deg:"), {"nominal.joint_deg", "unknown key"}},
      {"short vector",
       edit("position: [0.1, 0.0, 0.8]", "position: [0.1, 0.0]"),
       {"com.position", "3 numbers"}},
      {"non-number",
       edit("position: [0.1, 0.0, 0.8]", "position: [0.1, abc, 0.8]"),
       {"com.position[1]", "abc"}},
      {"nan", edit("position: [0.1, 0.0, 0.8]", "position: [0.1, .nan, 0.8]"), {"com.position[1]", "finite"}},
      {"inf",
       edit("position: [0.5, -0.3, 1.0]", "position: [.inf, -0.3, 1.0]"),
       {"hands[0].position[0]", "finite"}},
      {"bad axis", edit("com:\n", "com:\n  axes: [x, w]\n"), {"com.axes[1]", "'w'"}},
      {"zero weight", edit("waist_yaw: 10", "waist_yaw: 0"), {"nominal.weights.waist_yaw", "> 0"}},
      {"duplicate joint",
       edit("    waist_yaw: 5\n", "    waist_yaw: 5\n    r_knee: 3\n"),
       {"nominal.symmetric_joints_deg", "r_knee", "twice"}},
      {"bad iterations", edit("max_iterations: 50", "max_iterations: 0"), {"solver.max_iterations"}},
      {"foot without frame",
       edit("  - frame: r_sole\n    position", "  - position"),
       {"feet[0].frame", "missing"}},
  };
  for (const BadCase& c : cases) {
    const std::string msg = errorOf(c.text);
    ASSERT_FALSE(msg.empty()) << c.what << ": accepted";
    for (const std::string& part : c.must_contain)
      EXPECT_NE(msg.find(part), std::string::npos) << c.what << ": '" << msg << "' lacks '" << part << "'";
  }
}

TEST(posture_scenario, ErrorsCarryTheYamlLine) {
  // com.position is on line 8 of the valid document.
  const std::string msg = errorOf(edit("position: [0.1, 0.0, 0.8]", "position: [0.1, 0.0]"));
  EXPECT_NE(msg.find("line 8"), std::string::npos) << msg;
}
