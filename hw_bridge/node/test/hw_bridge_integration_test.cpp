// hw_bridge through real processes: hw_bridge + drive_emulator (user-space CAN buses, the emulated
// drives and sensors) + the pd_hold TEST FIXTURE on the test's own DDS domain. Faults are injected
// through the emulator's control socket; what reached the drives is read back from the bridge's
// recording (tau_sent / cw = what the master encoded into the RPDOs).
//
// The buses run the shipped plan with longer supervision times (PDO timeout 1 s instead of 5 ms,
// heartbeat / consumer timeouts 2 s instead of 300 ms, enable timeout 3 s, SDO timeout 1 s), and the
// realtime DDS deadline is 200 ms instead of 10 ms (a copy of the QoS file), because this shared
// 2-core CI machine stalls processes for tens to hundreds of milliseconds under load (the bus plan,
// the drives, the master and the fault paths are otherwise the robot's).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "harness.hpp"
#include "health_watcher.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/dds/participant.hpp"
#include "toro/dds/types.hpp"
#include "toro/hw_bridge/bus_setup.hpp"

using namespace std::chrono_literals;
using namespace toro::test;

namespace {

std::string testBusFile(const std::string& dir, const std::string& data_bitrate = "8000000") {
  std::string yaml = readFile(toro::hw_bridge::defaultBusFile());
  auto replace = [&](const std::string& from, const std::string& to) {
    std::size_t at = 0;
    int count = 0;
    while ((at = yaml.find(from, at)) != std::string::npos) {
      yaml.replace(at, from.size(), to);
      at += to.size();
      ++count;
    }
    EXPECT_GT(count, 0) << "shipped bus file has no '" << from << "'";
  };
  replace("pdo_timeout_ms: 5 ", "pdo_timeout_ms: 1000 ");
  replace("drive_consumer_timeout_ms: 300", "drive_consumer_timeout_ms: 2000");
  replace("heartbeat_timeout_ms: 300", "heartbeat_timeout_ms: 2000");
  replace("enable_timeout_ms: 500", "enable_timeout_ms: 3000");
  replace("sdo_timeout_ms: 50", "sdo_timeout_ms: 1000");
  replace("data_bitrate: 8000000", "data_bitrate: " + data_bitrate);
  const std::string path = dir + "/buses.yaml";
  std::ofstream(path) << yaml;
  return path;
}

std::string testQosFile(const std::string& dir) {
  const std::string path = dir + "/qos.xml";
  EXPECT_GT(writeQosWithRealtimeDeadline(path, 200'000'000), 0)
      << "the QoS file has no 10 ms realtime deadline";
  return path;
}

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int col(const std::string& n) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == n) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no column " << n;
    return 0;
  }
};

Csv readCsv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return c;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) c.names.push_back(f);
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');)
      r.push_back(f == "nan" || f == "-nan" ? NAN : std::strtod(f.c_str(), nullptr));
    if (r.size() == c.names.size()) c.rows.push_back(std::move(r));
  }
  return c;
}

// One run: emulator, (optionally) pd_hold, bridge, all on a fresh domain and run folder.
struct HwRun {
  HwRun(const std::string& name, int salt, const std::string& plant, bool with_pd_hold = true,
        const std::vector<std::string>& pd_hold_settings = {})
      : dir(freshDir(name)), domain(uniqueDomain(salt)), watch("hw_bridge_test", domain, testQosFile(dir)) {
    buses = testBusFile(dir);
    const std::vector<std::string> common{
        "--domain", std::to_string(domain), "--mode", "realtime", "--run-dir",
        dir,        "--scenario",           "stand",  "--qos",    dir + "/qos.xml"};
    auto args = [&](std::vector<std::string> extra) {
      std::vector<std::string> a = common;
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
    emulator = std::make_unique<Child>(binDir() + "/drive_emulator",
                                       args({"--config", buses, "--set", "plant=" + plant}),
                                       dir + "/drive_emulator.log");
    if (with_pd_hold) {
      std::vector<std::string> a = common;
      for (const auto& kv : pd_hold_settings) a.insert(a.end(), {"--set", kv});
      pd_hold = std::make_unique<Child>(binDir() + "/pd_hold", a, dir + "/pd_hold.log");
    }
    bridge = std::make_unique<Child>(binDir() + "/hw_bridge",
                                     args({"--config", buses, "--set", "realtime_max_lag=500"}),
                                     dir + "/hw_bridge.log");
  }
  std::uint64_t tick() const { return watch.get("hw_bridge") ? watch.get("hw_bridge")->last_tick() : 0; }
  toro::msg::ProcessState state() const {
    return watch.get("hw_bridge") ? watch.get("hw_bridge")->state() : toro::msg::PROCESS_STARTING;
  }
  std::uint32_t reason() const { return watch.get("hw_bridge") ? watch.get("hw_bridge")->safe_reason() : 0; }
  std::string message() const {
    return watch.get("hw_bridge") ? watch.get("hw_bridge")->message().to_string() : "";
  }
  std::string logs() const {
    return readFile(dir + "/hw_bridge.log") + "\n--- emulator:\n" + readFile(dir + "/drive_emulator.log");
  }

  // Running with commands from pd_hold for a while.
  bool waitRunning(std::uint64_t ticks) {
    return watch.waitFor([&] { return tick() > ticks && state() == toro::msg::PROCESS_RUNNING; }, 60s);
  }
  void control(const std::string& cmd) {
    const std::string path = dir + "/drive_emulator.ctl";
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    ASSERT_LT(path.size(), sizeof(addr.sun_path));
    std::memcpy(addr.sun_path, path.c_str(), path.size());
    const int fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::sendto(fd, cmd.data(), cmd.size(), 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr),
              static_cast<ssize_t>(cmd.size()))
        << path << ": " << std::strerror(errno);
    ::close(fd);
  }
  // SIGINT to the bridge (safe-state output, NMT stop, exit 0), then the others.
  int stop() {
    bridge->signal(SIGINT);
    const auto code = bridge->wait(20s);
    if (pd_hold) pd_hold->signal(SIGINT);
    if (emulator) emulator->signal(SIGINT);
    if (pd_hold) pd_hold->wait(10s);
    if (emulator) emulator->wait(10s);
    return code.value_or(-1);
  }

  std::string dir;
  int domain;
  std::string buses;
  HealthWatcher watch;
  std::unique_ptr<Child> emulator, pd_hold, bridge;
};

// Per robot joint: safe-state damping gain, torque limit and torque quantum of the plan.
struct JointLimits {
  double kd, limit, quantum;
};
std::vector<JointLimits> planLimits(const std::string& bus_file) {
  const auto plan = toro::canopen::loadBusPlan(bus_file);
  std::vector<JointLimits> out(toro::kNumJoints);
  for (const auto& b : plan.buses) {
    for (const auto& d : b.drives) {
      for (std::size_t r = 0; r < toro::kNumJoints; ++r) {
        if (toro::kJointNames[r] == d.joint)
          out[r] = {d.dampingNmsPerRad, d.torqueLimitNm, d.scaling.ratedTorqueNm / 1000};
      }
    }
  }
  return out;
}

// Every row from `from` on sent only the safe state: -kd*qd within limits (quantised to per mille), or
// zero torque with disable voltage / quick stop. Returns the number of rows checked.
std::size_t expectOnlySafeOutput(const Csv& csv, std::size_t from, const std::vector<JointLimits>& lim) {
  std::size_t checked = 0;
  for (std::size_t i = from; i < csv.rows.size(); ++i) {
    const auto& row = csv.rows[i];
    for (std::size_t j = 0; j < toro::kNumJoints; ++j) {
      const std::string n(toro::kJointNames[j]);
      const double sent = row[csv.col("tau_sent_" + n)];
      const int cw = static_cast<int>(row[csv.col("cw_" + n)]);
      const double qd = row[csv.col("qd_" + n)];
      const double expected = std::clamp(-lim[j].kd * qd, -lim[j].limit, lim[j].limit);
      const bool damping = std::abs(sent - expected) <= lim[j].quantum * 1.01 + 1e-9;
      const bool disabled = sent == 0.0 && (cw == 0x0000 || cw == 0x0002 || cw == 0x0006);
      if (!(damping || disabled)) {
        ADD_FAILURE() << "row " << i << " (tick " << row[0] << ") joint " << n << ": sent " << sent
                      << " N·m with controlword " << cw << ", safe state is " << expected << " (qd " << qd
                      << ")";
        return checked;
      }
    }
    ++checked;
  }
  return checked;
}

std::size_t firstSafeRow(const Csv& csv) {
  const int c = csv.col("safe_reason");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    if (csv.rows[i][c] != 0) return i;
  }
  return csv.rows.size();
}

}  // namespace

// Input checks at start-up: lockstep is refused (hardware cannot be stepped), so is a bus plan above
// the load limit (the planner's message, naming the bus), both with exit code 2.
TEST(HwBridgeIntegration, RefusesLockstepAndOverloadedPlans) {
  const std::string dir = freshDir("hw_refuse");
  // Runs hw_bridge with `args`, expects exit code 2 and returns its log.
  auto refusedLog = [&](std::vector<std::string> args, int salt, const std::string& log) {
    args.insert(args.end(), {"--domain", std::to_string(uniqueDomain(salt))});
    Child c(binDir() + "/hw_bridge", args, dir + "/" + log);
    const auto code = c.wait(30s);
    EXPECT_TRUE(code.has_value() && *code == 2) << log << ": exit " << (code ? *code : -1);
    return readFile(dir + "/" + log);
  };
  const std::string lockstep = refusedLog({"--mode", "lockstep"}, 20, "lockstep.log");
  EXPECT_NE(lockstep.find("realtime only"), std::string::npos) << lockstep;

  const std::string slow = testBusFile(dir, "5000000");  // 5 Mbit/s data phase: arms above 70 %
  const std::string overload = refusedLog({"--mode", "realtime", "--config", slow}, 21, "overload.log");
  EXPECT_NE(overload.find("right_arm"), std::string::npos) << overload;
  EXPECT_NE(overload.find("load"), std::string::npos) << overload;

  // The emulated plan's stretched cycle on real CAN: refused before any bus is opened.
  const std::string real = dir + "/socketcan_stretched.yaml";
  const std::string shipped = toro::hw_bridge::defaultBusFile();
  std::ofstream(real) << "base: " << shipped.substr(0, shipped.rfind('/'))
                      << "/toro_buses_emulated.yaml\ntransport: socketcan\n";
  const std::string stretched = refusedLog({"--mode", "realtime", "--config", real}, 22, "stretched.log");
  EXPECT_NE(stretched.find("socketcan_stretched.yaml: timing.feedback_wait_us 3000"), std::string::npos)
      << stretched;
}

// The Bullet plant behind the emulated drives, pd_hold commanding through DDS and CAN: the drives get
// the commanded torques.
TEST(HwBridgeIntegration, PdHoldCommandsReachTheDrivesThroughTheCanPath) {
  HwRun run("hw_hold", 22, "bullet");
  ASSERT_TRUE(run.waitRunning(3000)) << "state " << run.state() << " " << run.message() << "\n" << run.logs();
  EXPECT_EQ(run.reason(), 0u) << run.message();
  ASSERT_EQ(run.stop(), 0) << run.logs();

  const auto bridge = readCsv(run.dir + "/recording/hw_bridge.csv");
  ASSERT_GT(bridge.rows.size(), 3000u);
  // While armed the drives got what pd_hold asked for (to the per-mille quantum), and it was not zero.
  const auto lim = planLimits(run.buses);
  const std::size_t safe_from = firstSafeRow(bridge);
  std::size_t compared = 0;
  double largest = 0;
  for (std::size_t i = 0; i < safe_from; ++i) {
    if (bridge.rows[i][bridge.col("command_status")] != 0) continue;  // enabling: zero torque
    for (std::size_t j = 0; j < toro::kNumJoints; ++j) {
      const std::string n(toro::kJointNames[j]);
      const double req =
          std::clamp(bridge.rows[i][bridge.col("tau_requested_" + n)], -lim[j].limit, lim[j].limit);
      const double sent = bridge.rows[i][bridge.col("tau_sent_" + n)];
      ASSERT_NEAR(sent, req, lim[j].quantum * 0.51) << "tick " << bridge.rows[i][0] << " joint " << n;
      largest = std::max(largest, std::abs(sent));
    }
    ++compared;
  }
  EXPECT_GT(compared, 2000u) << "too few armed ticks with commands";
  EXPECT_GT(largest, 10.0) << "pd_hold's gravity compensation never reached the drives";
}

// Standing 10 s through the CAN path is proven with the balance controller (the requirement
// once it landed): integration_balance_test BalanceCan.StandsTenSecondsThroughTheCanBusesAndTheDriveEmulator.
// The pd_hold fixture's standing test was removed: its gains scale with the joint effort, and no
// single scale holds both the light wrists and the legs against the CAN path's delay (8 of 9 runs at
// Kp = 2·effort, Kd = 0.08·effort; falls at its defaults).

// Each CAN fault puts the bridge in its safe state (SAFE_DRIVE_FAULT with the master's fault text), and
// from then on only the safe-state output reaches the drives.
struct FaultCase {
  const char* name;
  const char* command;  // control socket command; "" = kill the emulator
  const char* text;     // expected in the health message
};
class HwBridgeFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(HwBridgeFault, TripsSafeStateAndSendsOnlySafeOutput) {
  const auto& fc = GetParam();
  HwRun run(std::string("hw_fault_") + fc.name, 30 + static_cast<int>(std::strlen(fc.name)), "placeholder");
  ASSERT_TRUE(run.waitRunning(1000)) << "state " << run.state() << " " << run.message() << "\n" << run.logs();
  const std::uint64_t before = run.tick();
  if (std::strlen(fc.command) == 0) {
    run.emulator->signal(SIGKILL);
    run.emulator->wait(5s);
  } else {
    run.control(fc.command);
  }
  ASSERT_TRUE(run.watch.waitFor([&] { return run.state() == toro::msg::PROCESS_SAFE; }, 10s))
      << run.message() << "\n"
      << run.logs();
  EXPECT_TRUE(run.reason() & toro::msg::SAFE_DRIVE_FAULT) << run.message();
  EXPECT_NE(run.message().find(fc.text), std::string::npos) << run.message();
  std::this_thread::sleep_for(1s);  // keep sending in the safe state for a while
  ASSERT_EQ(run.stop(), 0) << run.logs();

  const auto csv = readCsv(run.dir + "/recording/hw_bridge.csv");
  const std::size_t first = firstSafeRow(csv);
  ASSERT_LT(first, csv.rows.size()) << "no safe row recorded";
  EXPECT_GE(csv.rows[first][0], static_cast<double>(before)) << "safe before the fault was injected";
  EXPECT_TRUE(static_cast<std::uint32_t>(csv.rows[first][csv.col("safe_reason")]) &
              toro::msg::SAFE_DRIVE_FAULT);
  EXPECT_GT(expectOnlySafeOutput(csv, first, planLimits(run.buses)), 100u);
}

INSTANTIATE_TEST_SUITE_P(Faults, HwBridgeFault,
                         ::testing::Values(FaultCase{"bus_off", "bus_off right_leg", "bus-off"},
                                           FaultCase{"drive_fault", "drive_fault left_arm 4", "l_elbow"},
                                           FaultCase{"heartbeat", "heartbeat_stop torso 2", "neck_yaw"},
                                           FaultCase{"emulator_killed", "", "CAN fault"}),
                         [](const auto& info) { return std::string(info.param.name); });

// Re-arm: refused while the cause is present (bus still off), accepted once it is gone; the drives get
// commands again.
TEST(HwBridgeIntegration, RearmAfterARecoverableFault) {
  HwRun run("hw_rearm", 40, "placeholder");
  ASSERT_TRUE(run.waitRunning(1000)) << run.message() << "\n" << run.logs();
  run.control("bus_off left_leg");
  ASSERT_TRUE(run.watch.waitFor([&] { return run.state() == toro::msg::PROCESS_SAFE; }, 10s)) << run.logs();
  run.watch.request(toro::msg::OP_REARM);
  std::this_thread::sleep_for(1s);
  run.watch.poll();
  EXPECT_EQ(run.state(), toro::msg::PROCESS_SAFE) << "re-armed while the bus is still off";
  run.control("bus_on left_leg");
  std::this_thread::sleep_for(500ms);  // heartbeats of the left leg fresh again
  run.watch.request(toro::msg::OP_REARM);
  ASSERT_TRUE(run.watch.waitFor([&] { return run.state() == toro::msg::PROCESS_RUNNING; }, 10s))
      << run.message() << "\n"
      << run.logs();
  EXPECT_EQ(run.reason(), 0u);
  const std::uint64_t rearmed_at = run.tick();
  ASSERT_TRUE(run.watch.waitFor([&] { return run.tick() > rearmed_at + 1000; }, 20s));
  EXPECT_EQ(run.state(), toro::msg::PROCESS_RUNNING) << run.message();
  ASSERT_EQ(run.stop(), 0) << run.logs();
  const auto csv = readCsv(run.dir + "/recording/hw_bridge.csv");
  // After the re-arm the master runs again and sends the commanded torques (status Ok).
  bool ok_after = false;
  for (std::size_t i = firstSafeRow(csv); i < csv.rows.size(); ++i) {
    if (csv.rows[i][csv.col("safe_reason")] == 0 && csv.rows[i][csv.col("command_status")] == 0)
      ok_after = true;
  }
  EXPECT_TRUE(ok_after) << "no commanded torque reached the drives after the re-arm";
}

// A JointCommand with a NaN never reaches the drives: before it, the test's distinctive torque is sent;
// from the NaN on (every command from the 1500th carries one: a single best-effort sample may be lost),
// only the safe state, and no non-finite value appears anywhere in what was sent.
TEST(HwBridgeIntegration, MalformedCommandNeverReachesTheDrives) {
  HwRun run("hw_nan", 41, "placeholder", /*with_pd_hold=*/false);
  auto state_reader = run.watch.participant().makeReader<toro::msg::RobotState>(
      toro::dds::topics::kRobotState, toro::dds::periodicProfile(toro::RunMode::kRealtime));
  auto command_writer = run.watch.participant().makeWriter<toro::msg::JointCommand>(
      toro::dds::topics::kJointCommand, toro::dds::periodicProfile(toro::RunMode::kRealtime));
  toro::msg::RobotState s;
  toro::msg::JointCommand c;
  c.torque().assign(toro::kNumJoints, 1.25);
  std::uint64_t answered = 0, nan_at = 0;
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < end && (nan_at == 0 || answered < nan_at + 300)) {
    while (state_reader->take(s)) {
      c.header().tick(s.header().tick());
      if (answered >= 1500) {  // every command from then on: realtime's data is best effort
        c.torque()[7] = std::nan("");
        if (nan_at == 0) nan_at = answered;
      } else {
        c.torque()[7] = 1.25;
      }
      command_writer->write(c);
      ++answered;
    }
    std::this_thread::sleep_for(200us);
  }
  ASSERT_GT(nan_at, 0u) << "the bridge published too few states\n" << run.logs();
  ASSERT_TRUE(run.watch.waitFor([&] { return run.state() == toro::msg::PROCESS_SAFE; }, 10s)) << run.logs();
  EXPECT_TRUE(run.reason() & toro::msg::SAFE_MALFORMED_COMMAND) << run.message();
  ASSERT_EQ(run.stop(), 0) << run.logs();

  const auto csv = readCsv(run.dir + "/recording/hw_bridge.csv");
  const std::size_t first = firstSafeRow(csv);
  ASSERT_LT(first, csv.rows.size());
  bool distinctive_sent = false;
  for (std::size_t i = 0; i < first; ++i) {
    const auto& r = csv.rows[i];
    if (r[csv.col("command_status")] == 0 && std::abs(r[csv.col("tau_sent_l_hip_pitch")] - 1.25) < 0.06) {
      distinctive_sent = true;
    }
  }
  EXPECT_TRUE(distinctive_sent) << "the valid commands before the NaN never reached the drives";
  for (const auto& r : csv.rows) {
    for (double v : r) ASSERT_TRUE(std::isfinite(v)) << "non-finite value in the recording at tick " << r[0];
  }
  EXPECT_GT(expectOnlySafeOutput(csv, first, planLimits(run.buses)), 100u);
}
