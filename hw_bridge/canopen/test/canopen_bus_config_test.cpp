// Bus file parsing and validation (errors name file, key, problem), default 27-joint plan, bus-load
// computation against a hand count, refusal of an overloaded plan.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "toro/core/robot_layout.hpp"
#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"
#include "toro_can/memory_bus.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

using namespace toro::canopen;
using toro::testing::errorMessageOf;
using toro::testing::expectErrorMentioning;

namespace {
const std::vector<std::string> kRobotJoints(toro::kJointNames.begin(), toro::kJointNames.end());

std::string errorOf(const std::string& yaml) {
  return errorMessageOf<BusConfigError>([&] { parseBusPlan(yaml, "bad.yaml"); });
}

const char* k_minimal = R"(
buses:
  - name: b
    interface: can9
    drives:
      - {joint: j, node_id: 1, torque_limit_nm: 10}
)";
}  // namespace

TEST(CanopenBusConfig, DefaultPlanCoversTheRobot) {
  const BusPlan p = loadBusPlan(TORO_CANOPEN_DEFAULT_BUSES);
  EXPECT_EQ(p.jointCount(), 27u);
  EXPECT_NO_THROW(checkJointCoverage(p, kRobotJoints));
  EXPECT_EQ(p.buses.size(), 5u);
  EXPECT_DOUBLE_EQ(p.rateHz, 1000.0);
  EXPECT_EQ(p.sdoRetries, 3);
  // Efforts from the reference sheet: r_hip_roll 176, r_wrist_roll 35, l_wrist_roll 40, neck 8.4 N·m.
  for (const auto& b : p.buses)
    for (const auto& d : b.drives) {
      if (d.joint == "r_hip_roll") {
        EXPECT_DOUBLE_EQ(d.torqueLimitNm, 176);
      }
      if (d.joint == "r_wrist_roll") {
        EXPECT_DOUBLE_EQ(d.torqueLimitNm, 35);
      }
      if (d.joint == "l_wrist_roll") {
        EXPECT_DOUBLE_EQ(d.torqueLimitNm, 40);
      }
      if (d.joint == "neck_pitch") {
        EXPECT_DOUBLE_EQ(d.torqueLimitNm, 8.4);
      }
      EXPECT_DOUBLE_EQ(d.scaling.ratedTorqueNm, d.torqueLimitNm * 0.5) << d.joint;
    }
  const auto loads = checkBusLoad(p);  // must not throw
  for (const auto& l : loads) EXPECT_LT(l.load, p.loadLimit) << l.bus;
}

TEST(CanopenBusConfig, CoverageErrorsNameJoints) {
  BusPlan p = parseBusPlan(k_minimal, "min.yaml");
  expectErrorMentioning<BusConfigError>([&] { checkJointCoverage(p, {"j", "k"}); }, {"missing joints [k]"});
  expectErrorMentioning<BusConfigError>([&] { checkJointCoverage(p, {"k"}); },
                                        {"joints not in the robot [j]"});
}

TEST(CanopenBusConfig, LoadMatchesHandCount) {
  // One drive at 1 Mbit/s / 5 Mbit/s, 1 kHz, heartbeats every 100 ms (drive + master).
  // SYNC classic 0 B: 55 bits. RPDO FD 4 B: nominal 33, data 5 + 32 + 9 stuff + 4 + 17 + 6 + 1 = 74.
  // TPDO FD 12 B: nominal 33, data 154. Heartbeat classic 1 B: 34 + 8 + floor(41/4) + 13 = 65 bits,
  // 2 per 100 cycles = 1.3 bits per cycle.
  // Nominal: 55 + 33 + 33 + 1.3 = 122.3 bits = 122.3 us; data: 228 bits / 5 Mbit/s = 45.6 us.
  const std::string y = std::string(k_minimal) + "    nominal_bitrate: 1000000\n    data_bitrate: 5000000\n";
  const BusPlan p = parseBusPlan(y, "one.yaml");
  const auto l = computeBusLoad(p);
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0].framesPerCycle, 3u);
  EXPECT_DOUBLE_EQ(l[0].cyclicBitsNominal, 121.0);
  EXPECT_DOUBLE_EQ(l[0].cyclicBitsData, 228.0);
  EXPECT_NEAR(l[0].busTimePerCycleUs, 167.9, 1e-9);
  EXPECT_NEAR(l[0].load, 0.1679, 1e-12);
}

TEST(CanopenBusConfig, OverloadedPlanIsRefusedNamingBusAndMargin) {
  std::string text = toro::testing::readText(TORO_CANOPEN_DEFAULT_BUSES);
  // Same plan with a 5 Mbit/s data phase. right_leg: nominal 13 frames 451 bits + 7 heartbeats/100
  // x 65 = 455.55 us; data 6 x (74 + 154) = 1368 bits = 273.6 us -> 729.15 us = 72.9 %.
  for (std::size_t pos; (pos = text.find("data_bitrate: 8000000")) != std::string::npos;)
    text.replace(pos, 21, "data_bitrate: 5000000");
  const BusPlan p = parseBusPlan(text, "slow.yaml");
  // torso: nominal 352 + 7 x 0.65 = 356.55 us; data 3 x 74 + 3 x 154 + IMU 519 + 2 x F/T 279 = 1761
  // bits = 352.2 us -> 708.75 us = 70.9 %.
  expectErrorMentioning<BusConfigError>(
      [&] { checkBusLoad(p); },
      {"slow.yaml", "bus 'right_leg' load 72.9% exceeds the limit 70.0% by 2.9 percentage points",
       "bus 'left_arm'", "bus 'torso' load 70.9% exceeds the limit 70.0% by 0.9 percentage points"});
  // The master refuses the same plan at construction.
  std::vector<std::unique_ptr<toro::can::CanBus>> eps;
  auto medium = toro::can::MemoryBusMedium::create();
  for (std::size_t i = 0; i < p.buses.size(); ++i) eps.push_back(medium->attach("m"));
  expectErrorMentioning<BusConfigError>([&] { CanopenMaster m(p, std::move(eps)); },
                                        {"bus 'right_leg' load 72.9%"});
}

TEST(CanopenBusConfig, YamlErrorsNameFileKeyAndProblem) {
  struct Case {
    std::string yaml, expect;
  };
  const std::string base = "buses:\n  - name: b\n    interface: can9\n    drives:\n      - ";
  const std::vector<Case> cases = {
      {"", "bad.yaml: <top level>: file is empty"},
      {"rate_hz: 1000\n", "bad.yaml: buses: missing required key"},
      {"buses: []\n", "bad.yaml: buses: must be a non-empty list"},
      {base + "{joint: j, node_id: 130, torque_limit_nm: 1}\n",
       "bad.yaml: buses[0].drives[0].node_id: 130 is out of range [1, 127]"},
      {base + "{joint: j, node_id: 1, torque_limt_nm: 1}\n",
       "bad.yaml: buses[0].drives[0].torque_limt_nm: unknown key"},
      {base + "{joint: j, node_id: 1}\n",
       "bad.yaml: buses[0].drives[0].torque_limit_nm: missing required key"},
      {base + "{joint: j, node_id: 1, torque_limit_nm: lots}\n",
       "bad.yaml: buses[0].drives[0].torque_limit_nm: 'lots' is not a number"},
      {base + "{joint: j, node_id: 1, torque_limit_nm: .nan}\n",
       "bad.yaml: buses[0].drives[0].torque_limit_nm: must be finite"},
      {base + "{joint: j, node_id: 1, torque_limit_nm: 1, sign: 0}\n",
       "buses[0].drives[0].sign: must be +1 or -1"},
      {base +
           "{joint: j, node_id: 1, torque_limit_nm: 1}\n      - {joint: j, node_id: 2, torque_limit_nm: 1}\n",
       "buses[0].drives[1].joint: joint 'j' appears twice"},
      {base +
           "{joint: j, node_id: 1, torque_limit_nm: 1}\n      - {joint: k, node_id: 1, torque_limit_nm: 1}\n",
       "buses[0].drives[1].node_id: node id 1 used twice on bus 'b'"},
      {base + "{joint: j, node_id: 127, torque_limit_nm: 1}\n",
       "buses[0].drives[0].node_id: equals master_node_id"},
      {base + "{joint: j, node_id: 1, torque_limit_nm: 100, rated_torque_nm: 1}\n",
       "torque_limit_nm: limit exceeds 32.767 x rated torque"},
      {"transport: can\n" + base + "{joint: j, node_id: 1, torque_limit_nm: 1}\n",
       "bad.yaml: transport: 'can' is not one of socketcan, userspace"},
      {"timing: {drive_heartbeat_ms: 100, heartbeat_timeout_ms: 50}\n" + base +
           "{joint: j, node_id: 1, torque_limit_nm: 1}\n",
       "timing.heartbeat_timeout_ms: must be longer than timing.drive_heartbeat_ms (100)"},
      {"timing: {sdo_retries: 11}\n" + base + "{joint: j, node_id: 1, torque_limit_nm: 1}\n",
       "timing.sdo_retries: 11 is out of range [0, 10]"},
      {"buses:\n  - name: b\n    interface: can9\n    data_bitrate: 500000\n    drives:\n      - {joint: j, "
       "node_id: 1, "
       "torque_limit_nm: 1}\n",
       "buses[0].data_bitrate: must be >= nominal_bitrate (1000000)"},
      {"buses: [ {name: b, interface: x, drives: [ {joint: j, node_id: 1, torque_limit_nm: 1} ]\n",
       "bad.yaml: <yaml>: parse error"},
  };
  for (const Case& c : cases) {
    const std::string m = errorOf(c.yaml);
    EXPECT_NE(m.find(c.expect), std::string::npos) << "yaml:\n" << c.yaml << "\nerror: " << m;
  }
  EXPECT_EQ(errorMessageOf<BusConfigError>([] { loadBusPlan("/nonexistent/buses.yaml"); }),
            "/nonexistent/buses.yaml: cannot open bus file");
}

TEST(CanopenBusConfig, BusConfigForTransport) {
  BusPlan p = parseBusPlan(std::string("transport: socketcan\nrun_dir: /tmp/x\n") + k_minimal, "t.yaml");
  const auto c = makeBusConfig(p, 0);
  EXPECT_EQ(c.kind, toro::can::BusConfig::Kind::kSocketCan);
  EXPECT_EQ(c.name, "can9");
  EXPECT_EQ(c.runDir, "/tmp/x");
  EXPECT_EQ(c.dataBitrate, 5000000u);
}

TEST(CanopenBusConfig, UserSpaceQuantumReachesTheHubConfig) {
  const BusPlan p = parseBusPlan(std::string("userspace_quantum_us: 150\n") + k_minimal, "q.yaml");
  EXPECT_EQ(makeBusConfig(p, 0).deliveryQuantum, std::chrono::microseconds(150));
  EXPECT_EQ(makeBusConfig(parseBusPlan(k_minimal, "m.yaml"), 0).deliveryQuantum.count(), 0);
  EXPECT_NE(errorOf(std::string("userspace_quantum_us: 5000\n") + k_minimal).find("userspace_quantum_us"),
            std::string::npos);
}

// The emulated plan is the robot's with other timeouts: same buses, drives and loads.
TEST(CanopenBusConfig, EmulatedPlanIsTheRobotPlanWithRelaxedTimeouts) {
  const std::string dir =
      std::string(TORO_CANOPEN_DEFAULT_BUSES).substr(0, std::string(TORO_CANOPEN_DEFAULT_BUSES).rfind('/'));
  const BusPlan robot = loadBusPlan(TORO_CANOPEN_DEFAULT_BUSES);
  const BusPlan emulated = loadBusPlan(dir + "/toro_buses_emulated.yaml");
  EXPECT_EQ(emulated.jointNames(), robot.jointNames());
  EXPECT_EQ(emulated.buses.size(), robot.buses.size());
  EXPECT_EQ(emulated.pdoTimeoutMs, 1000);
  EXPECT_EQ(emulated.heartbeatTimeoutMs, 2000);
  EXPECT_EQ(emulated.driveHeartbeatMs, robot.driveHeartbeatMs);  // not overridden: the base's
  EXPECT_EQ(emulated.sdoRetries, robot.sdoRetries);
  EXPECT_EQ(emulated.userspaceQuantumUs, robot.userspaceQuantumUs);
  EXPECT_EQ(robot.feedbackWaitUs, 800u);
  EXPECT_EQ(emulated.feedbackWaitUs, 3000u);  // the stretched cycle of the emulation
  const auto a = checkBusLoad(robot), b = checkBusLoad(emulated);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_DOUBLE_EQ(a[i].load, b[i].load);
}

TEST(CanopenBusConfig, BaseFileErrorsNameTheFiles) {
  const std::string dir = ::testing::TempDir();
  // Writes `yaml` to dir/name and returns loadBusPlan's error message ("" when it was accepted).
  auto loadError = [&](const std::string& name, const std::string& yaml) {
    std::ofstream(dir + "/" + name) << yaml;
    return errorMessageOf<BusConfigError>([&] { loadBusPlan(dir + "/" + name); });
  };
  const std::string missing = loadError("over.yaml", "base: missing.yaml\ntiming: {pdo_timeout_ms: 10}\n");
  EXPECT_NE(missing.find("missing.yaml"), std::string::npos)
      << "a missing base file was accepted: " << missing;
  EXPECT_NE(missing.find("over.yaml"), std::string::npos) << missing;
  std::ofstream(dir + "/base.yaml") << k_minimal;
  const std::string range = loadError("over2.yaml", "base: base.yaml\ntiming: {pdo_timeout_ms: 0}\n");
  EXPECT_NE(range.find("timing.pdo_timeout_ms"), std::string::npos) << "out-of-range override: " << range;
  const std::string loop = loadError("loop.yaml", "base: loop.yaml\n");
  EXPECT_NE(loop.find("loop.yaml: base"), std::string::npos) << "a base loop: " << loop;
  const std::string list = loadError("list.yaml", "base: [a.yaml, b.yaml]\n");
  EXPECT_NE(list.find("list.yaml: base: expected a file name"), std::string::npos)
      << "a list as base: " << list;
}
