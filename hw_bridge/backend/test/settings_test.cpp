// hw_bridge's and the drive emulator's --set settings: read through the one settings reader, every bad
// value refused with the flag and the problem named (exit code 2 in the processes), nothing else taken.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "toro/hw_bridge/bus_setup.hpp"
#include "toro/hw_bridge/drive_emulator.hpp"
#include "toro/hw_bridge/hw_backend.hpp"

namespace {

using toro::NodeOptions;

NodeOptions withSettings(std::vector<std::string> extra) {
  NodeOptions o;
  o.extra = std::move(extra);
  return o;
}

// The message of the std::invalid_argument thrown by `read`, "" when it accepted.
template <class Read>
std::string refusal(Read read) {
  try {
    read();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(HwSettings, EveryKeyReachesItsFieldInItsUnit) {
  const auto s = toro::hw_bridge::hwSettingsFrom(
      withSettings({"realtime_max_lag=5", "startup_timeout_ms=1500", "connect_timeout_ms=250",
                    "stop_cycles=7", "contact_threshold_n=35", "feedback_wait_us=800", "plant=bullet"}));
  EXPECT_FALSE(s.core.lockstep);
  EXPECT_EQ(s.core.realtime_max_lag, 5u);
  EXPECT_EQ(s.core.startup_timeout_ns, 1'500'000'000);
  EXPECT_EQ(s.connect_timeout_ns, 250'000'000);
  EXPECT_EQ(s.stop_cycles, 7u);
  EXPECT_EQ(s.contact_threshold_n, 35.0);
  EXPECT_EQ(s.feedback_wait_ns, 800'000);
}

TEST(HwSettings, BadValuesAndUnknownKeysAreNamed) {
  auto hw = [](const char* kv) {
    return refusal([&] { toro::hw_bridge::hwSettingsFrom(withSettings({kv})); });
  };
  EXPECT_EQ(hw("feedback_wait_us=-1"), "--set feedback_wait_us=-1: expected a number in [0, 100000] us");
  EXPECT_EQ(hw("stop_cycles=nan"), "--set stop_cycles=nan: expected a number in [1, 10000] cycles");
  EXPECT_EQ(hw("plant=mujoco"), "--set plant=mujoco: expected one of 'bullet', 'placeholder'");
  const std::string unknown = hw("resend_ms=5");  // a sim_bridge key: not the CAN bridge's
  EXPECT_EQ(unknown.rfind("--set resend_ms: unknown hw_bridge setting (known: realtime_max_lag,", 0), 0u)
      << unknown;
}

TEST(EmulatorSettings, FaultsAreScheduledAndBadOnesNamed) {
  const toro::canopen::BusPlan plan = toro::hw_bridge::loadPlanForRun("", "");
  const std::string bus = plan.buses.at(0).name;
  const int node = plan.buses.at(0).drives.at(0).nodeId;
  const auto s = toro::hw_bridge::emulatorSettingsFrom(
      withSettings({"sync_gather_us=700", "plant=placeholder",
                    "fault=drive_fault " + bus + " " + std::to_string(node) + "@2.5",
                    "fault=bus_off " + bus + "@1"}),
      plan);
  EXPECT_EQ(s.sync_gather_ns, 700'000);
  EXPECT_TRUE(s.placeholder);
  ASSERT_EQ(s.scheduled.size(), 2u);
  EXPECT_EQ(s.scheduled[0].kind, toro::hw_bridge::FaultCommand::kDriveFault);
  EXPECT_EQ(s.scheduled[0].node, node);
  EXPECT_EQ(s.scheduled[0].at_s, 2.5);
  EXPECT_EQ(s.scheduled[1].kind, toro::hw_bridge::FaultCommand::kBusOff);
  EXPECT_EQ(s.scheduled[1].at_s, 1.0);

  auto emu = [&](const std::string& kv) {
    return refusal([&] { toro::hw_bridge::emulatorSettingsFrom(withSettings({kv}), plan); });
  };
  EXPECT_EQ(emu("sync_gather_us=10"), "--set sync_gather_us=10: expected a number in [50, 5000] us");
  EXPECT_EQ(emu("fault=bus_off " + bus), "--set fault=bus_off " + bus + ": expected CMD@SECONDS");
  EXPECT_EQ(emu("fault=bus_off " + bus + "@-1"),
            "--set fault=bus_off " + bus + "@-1: time after '@' must be seconds >= 0");
  EXPECT_EQ(emu("fault=bus_off " + bus + "@"),
            "--set fault=bus_off " + bus + "@: time after '@' must be seconds >= 0");
  EXPECT_NE(emu("fault=bus_off nowhere@1").find("no bus 'nowhere'"), std::string::npos)
      << emu("fault=bus_off nowhere@1");
  EXPECT_EQ(emu("realtime_max_lag=3").rfind("--set realtime_max_lag: unknown drive_emulator setting", 0), 0u);
}

}  // namespace
