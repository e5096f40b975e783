// sim_bridge's --set settings: the bridge's keys and the world's campaign knobs read through the one
// settings reader, every bad value refused with the flag and the problem named (exit code 2).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "toro/sim/sim_backend.hpp"

namespace {

toro::NodeOptions withSettings(std::vector<std::string> extra,
                               toro::RunMode mode = toro::RunMode::kLockstep) {
  toro::NodeOptions o;
  o.mode = mode;
  o.extra = std::move(extra);
  return o;
}

std::string refusal(const std::vector<std::string>& extra) {
  try {
    toro::sim::simSettingsFrom(withSettings(extra));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SimSettings, BridgeKeysReachTheCoreAndPushesAreSortedByStart) {
  const auto s = toro::sim::simSettingsFrom(
      withSettings({"command_timeout_ms=40", "resend_ms=9", "safe_damping=12", "realtime_max_lag=4",
                    "push=2:0,50,0:0.1;0.5:10,0,0:0.2:torso", "mass_scale=1.1", "friction=scenario"}));
  EXPECT_TRUE(s.core.lockstep);
  EXPECT_EQ(s.core.command_timeout_ns, 40'000'000);
  EXPECT_EQ(s.core.resend_ns, 9'000'000);
  EXPECT_EQ(s.core.default_damping, 12.0);
  EXPECT_EQ(s.core.realtime_max_lag, 4u);
  ASSERT_EQ(s.pushes.size(), 2u);
  EXPECT_EQ(s.pushes[0].start_s, 0.5);
  EXPECT_EQ(s.pushes[0].body, "torso");
  EXPECT_EQ(s.pushes[1].start_s, 2.0);
  EXPECT_EQ(toro::sim::simSettingsFrom(withSettings({"push=none"})).pushes.size(), 0u);
  EXPECT_FALSE(toro::sim::simSettingsFrom(withSettings({}, toro::RunMode::kRealtime)).core.lockstep);
  EXPECT_EQ(toro::sim::simSettingsFrom(withSettings({})).core.default_damping, 20.0);
}

TEST(SimSettings, BadValuesAndUnknownKeysAreNamed) {
  EXPECT_EQ(refusal({"resend_ms=0"}), "--set resend_ms=0: expected a number in [1, 10000] ms");
  EXPECT_EQ(refusal({"mass_scale=9"}), "--set mass_scale=9: expected a mass factor in [0.8, 1.2]");
  EXPECT_EQ(refusal({"friction=sticky"}),
            "--set friction=sticky: expected 'scenario' or a ground friction coefficient in [0.1, 2]");
  EXPECT_EQ(refusal({"sensor_noise=-1"}),
            "--set sensor_noise=-1: expected 'config' or a factor of the reference noise level in [0, 10]");
  EXPECT_EQ(refusal({"com_offset=0,0"}),
            "--set com_offset=0,0: expected DX,DY,DZ (three numbers, each in [-0.05, 0.05] m)");
  EXPECT_EQ(refusal({"plant=mujoco"}), "--set plant=mujoco: expected one of 'bullet', 'placeholder'");
  EXPECT_NE(refusal({"push=1:0,0:0.1"}).find("--set push=1:0,0:0.1: "), std::string::npos);
  const std::string unknown = refusal({"feedback_wait_us=1"});  // hw_bridge's key
  EXPECT_EQ(unknown.rfind("--set feedback_wait_us: unknown sim_bridge setting (known: realtime_max_lag,", 0),
            0u)
      << unknown;
}

TEST(SimSettings, ThePlaceholderPlantRefusesWorldKnobs) {
  try {
    toro::sim::makePlant(withSettings({"plant=placeholder", "mass_scale=1.1"}));
    FAIL() << "a world knob taken without a world";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "--set mass_scale: only with the Bullet plant (plant=placeholder has no simulated world)");
  }
  EXPECT_NE(toro::sim::makePlant(withSettings({"plant=placeholder", "friction=scenario", "mass_scale=1"})),
            nullptr);
}

}  // namespace
