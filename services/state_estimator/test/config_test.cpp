// Estimator configuration: the shipped file, and errors that name the file and the key.
#include <gtest/gtest.h>

#include <string>

#include "toro/state_estimator/config.hpp"
#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"

namespace toro::estimation {
namespace {

// The shipped text with the first occurrence of `from` replaced by `to`.
std::string edited(const std::string& from, const std::string& to) {
  return toro::testing::replacedOnce(toro::testing::readText(TORO_ESTIMATOR_CONFIG), from, to);
}

// Parses and expects a ConfigError whose message contains every fragment.
void expectError(const std::string& text, const std::vector<std::string>& fragments) {
  toro::testing::expectErrorMentioning<ConfigError>(
      [&] { core::parseConfig<EstimatorConfig>(text, "test.yaml"); }, fragments);
}

TEST(StateEstimatorConfig, ShippedFileHasThePaperGains) {
  const EstimatorConfig c = core::loadConfig<EstimatorConfig>(TORO_ESTIMATOR_CONFIG);
  EXPECT_EQ(c.observer_kd, 25.0);  // §IV-A
  EXPECT_EQ(c.observer_kp, 10.0);
  EXPECT_EQ(c.period, 0.001);
  EXPECT_EQ(c.source, TORO_ESTIMATOR_CONFIG);
  for (const auto& h : c.contacts) EXPECT_GT(h.on_force, h.off_force);
  EXPECT_EQ(c.contacts[0].on_force, 30.0);
  EXPECT_EQ(c.contacts[2].off_force, 5.0);
  EXPECT_TRUE(c.use_imu_acceleration);
  EXPECT_FALSE(c.align_yaw_to_feet);
  EXPECT_EQ(c.com_height, 0.0);
}

TEST(StateEstimatorConfig, ValuesAreRead) {
  const EstimatorConfig c = core::parseConfig<EstimatorConfig>(edited("kd: 25.0", "kd: 30.5"), "x.yaml");
  EXPECT_EQ(c.observer_kd, 30.5);
  EXPECT_EQ(c.source, "x.yaml");
  const EstimatorConfig d =
      core::parseConfig<EstimatorConfig>(edited("com_height: 0.0", "com_height: 0.85"), "x.yaml");
  EXPECT_EQ(d.com_height, 0.85);
}

TEST(StateEstimatorConfig, BadValuesNameTheFileAndTheKey) {
  expectError(edited("kd: 25.0", "kd: -1"), {"test.yaml", "com_observer.kd", "line", "must be in"});
  expectError(edited("kp: 10.0", "kp: .nan"), {"test.yaml", "com_observer.kp", "finite"});
  expectError(edited("kp: 10.0", "kp: ten"), {"com_observer.kp", "expected a number"});
  expectError(edited("acceleration: controller", "acceleration: wbc"),
              {"test.yaml", "com_observer.acceleration", "wbc", "contact_sensors"});
  expectError(edited("position_gain: 20.0", "position_gain: 900"),
              {"base_filter.position_gain", "must be in"});
  expectError(edited("r_sole: {on_force: 30.0, off_force: 10.0}", "r_sole: {on_force: 5.0, off_force: 10.0}"),
              {"contacts.r_sole.on_force"});
  expectError(edited("use_imu_acceleration: true", "use_imu_acceleration: maybe"),
              {"base_filter.use_imu_acceleration", "true or false"});
  expectError(edited("com_height: 0.0", "com_height: -0.5"), {"dcm.com_height"});
  expectError(edited("version: 1", "version: 2"), {"version"});
}

TEST(StateEstimatorConfig, UnknownAndMissingKeysAreErrors) {
  expectError(edited("kd: 25.0", "kd: 25.0\n  kdd: 3"), {"test.yaml", "com_observer.kdd", "unknown key"});
  expectError(edited("  kp: 10.0", ""), {"com_observer.kp", "missing required key"});
  expectError(edited("l_hand: {on_force: 15.0, off_force: 5.0}", ""), {"contacts.l_hand", "missing"});
  expectError(edited("dcm:", "dcmm:"), {"dcmm", "unknown key"});
  expectError("", {"test.yaml", "empty"});
  expectError("period: [0.001", {"test.yaml", "YAML syntax error"});
}

TEST(StateEstimatorConfig, MissingFileIsNamed) {
  toro::testing::expectErrorMentioning<ConfigError>(
      [] { core::loadConfig<EstimatorConfig>("/nonexistent/estimator.yaml"); },
      {"/nonexistent/estimator.yaml"});
}

}  // namespace
}  // namespace toro::estimation
