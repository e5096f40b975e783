// (g) wbc configuration: the shipped files load; bad input names the file and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>

#include "wbc_test_support.hpp"

namespace toro::wbc {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::string standText() {
  return readFile(std::string(TORO_WBC_CONFIG_DIR) + "/stand.yaml");
}

// Replaces the first match of `pattern` in the stand config and expects an error matching `expected`.
void expectError(const std::string& pattern, const std::string& replacement, const std::string& expected) {
  const std::string text = std::regex_replace(standText(), std::regex(pattern), replacement,
                                              std::regex_constants::format_first_only);
  ASSERT_NE(text, standText()) << "pattern " << pattern << " did not match";
  try {
    core::parseConfig<WbcConfig>(text, "bad.yaml");
    FAIL() << "no error for " << replacement;
  } catch (const WbcConfigError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(expected))) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.yaml: ", 0), 0u) << e.what();
  }
}

TEST(WbcConfig, ShippedScenarioFilesLoad) {
  const WbcConfig stand = test::scenarioConfig("stand");
  EXPECT_NEAR(stand.torque_limit_fraction, 0.75, 0.0);
  EXPECT_EQ(stand.feedforward, FeedforwardMode::kFull);
  EXPECT_NEAR(stand.feet.sole_length, 0.19, 0.0);
  EXPECT_NEAR(stand.hands[0].max_normal_force, 1000.0, 0.0);
  // Standing: force and moment errors weighed equally (a hip strategy for pushes); the multi-contact
  // scenarios keep the angular part 10x (their files say why).
  EXPECT_EQ(stand.wrench_weights[3], stand.wrench_weights[0]);
  EXPECT_GT(stand.squeeze_weight, 0.0);  // inherited by the chair and hardware_like, not the wall
  EXPECT_GT(test::scenarioConfig("chair").squeeze_weight, 0.0);
  EXPECT_GT(test::scenarioConfig("hardware_like").squeeze_weight, 0.0);
  EXPECT_EQ(test::scenarioConfig("wall").squeeze_weight, 0.0);
  for (const char* name : {"wall", "chair", "hardware_like"}) {
    const WbcConfig c = test::scenarioConfig(name);
    EXPECT_EQ(c.wrench_weights[3], 10.0 * c.wrench_weights[0]) << name;
  }
  const WbcConfig wall = test::scenarioConfig("wall");
  EXPECT_TRUE(wall.hands[1].normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
  const WbcConfig chair = test::scenarioConfig("chair");
  EXPECT_TRUE(chair.hands[0].normal.isApprox(Eigen::Vector3d(0, 0, 1)));
  const WbcConfig hw = test::scenarioConfig("hardware_like");
  EXPECT_NEAR(hw.hands[0].max_normal_force, 50.0, 0.0);
  EXPECT_NEAR(hw.hands[1].max_normal_force, 50.0, 0.0);
  for (const char* name : {"stand", "wall", "chair", "hardware_like"}) {
    EXPECT_NO_THROW(WholeBodyController(test::toroModel(), test::scenarioConfig(name))) << name;
  }
}

TEST(WbcConfig, MissingFileAndSyntaxErrorsNameTheSource) {
  try {
    core::loadConfig<WbcConfig>("/nonexistent/wbc.yaml");
    FAIL();
  } catch (const WbcConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/wbc.yaml"), std::string::npos) << e.what();
  }
  try {
    core::parseConfig<WbcConfig>("control_period: [0.001\n", "broken.yaml");
    FAIL();
  } catch (const WbcConfigError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("^broken.yaml: YAML syntax error"))) << e.what();
  }
  try {
    core::parseConfig<WbcConfig>("- 1\n- 2\n", "list.yaml");
    FAIL();
  } catch (const WbcConfigError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("^list.yaml: <top level>.*mapping"))) << e.what();
  }
}

TEST(WbcConfig, BadValuesNameTheKey) {
  expectError("control_period: 0.001", "control_period: -1", "control_period \\(line 4\\): must be > 0");
  expectError("control_period: 0.001 .*\n", "", "control_period.*missing required key");
  expectError("torque_limit_fraction: 0.75", "torque_limit_fraction: 1.5", "torque_limit_fraction.*<= 1");
  expectError("stiffness: \\[1500.0, 1500.0, 1500.0\\]", "stiffness: [1500.0, 1500.0]",
              "com_impedance.stiffness.*list of 3 numbers");
  expectError("stiffness: \\[1500.0, 1500.0, 1500.0\\]", "stiffness: [1500.0, -1.0, 1500.0]",
              "com_impedance.stiffness\\[1\\].*>= 0");
  expectError("damping: \\[50.0, 50.0, 50.0\\]", "damping: [50.0, .nan, 50.0]",
              "waist_impedance.damping\\[1\\].*finite");
  expectError("feedforward: full", "feedforward: fancy", "feedforward.*'full' or 'linear'");
  expectError("max_iterations: 200", "max_iterations: lots", "qp.max_iterations.*integer");
  expectError("regularization: 1.0e-4", "regularization: 0", "qp.regularization.*> 0");
  expectError("wrench_weights: \\[1.0,", "wrench_weights: [0.0,", "qp.wrench_weights.*> 0");
  expectError("squeeze_weight: 0.1", "squeeze_weight: -1", "qp.squeeze_weight.*>= 0");
  expectError("ramp_time: 0.1", "ramp_time: abc", "contacts.ramp_time.*expected a number, got 'abc'");
  expectError("cop_margin: 0.01", "cop_margin: 0.06", "contacts.feet.cop_margin.*no admissible CoP");
  expectError("normal: \\[-1.0, 0.0, 0.0\\]", "normal: [0.0, 0.0, 0.0]", "contacts.r_hand.normal.*non-zero");
  expectError("max_normal_force: 1000.0", "max_normal_force: -5",
              "contacts.r_hand.max_normal_force.*must be >");
  expectError("  feet:", "  fet:", "contacts.fet.*unknown key");
  expectError("friction: 0.7 ", "frictoin: 0.7 ", "contacts.feet.frictoin.*unknown key");
  expectError("default: 5.0", "default: 0", "safe_damping.default.*> 0");
}

TEST(WbcConfig, UnknownJointNamesAreReportedByTheController) {
  WbcConfig c = core::parseConfig<WbcConfig>(standText(), "joints.yaml");
  c.joint_overrides.emplace_back("r_tail", Eigen::Vector2d(1.0, 1.0));
  try {
    WholeBodyController wbc(test::toroModel(), c);
    FAIL();
  } catch (const WbcConfigError& e) {
    EXPECT_TRUE(
        std::regex_search(e.what(), std::regex("^joints.yaml: joint_impedance.joints.r_tail: no such joint")))
        << e.what();
  }
}

}  // namespace
}  // namespace toro::wbc
