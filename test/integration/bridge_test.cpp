// sim_bridge through real processes: safe mode on a killed command publisher and on every malformed
// command case (the test itself is the command publisher), checking the torques the bridge applied
// afterwards from its recording; and the PD + gravity TEST FIXTURE holding the robot in Bullet.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "harness.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/dds/types.hpp"

using namespace std::chrono_literals;
using namespace toro::test;

namespace {

std::vector<std::string> bridgeArgs(const std::string& run_dir, int domain, const std::string& controller,
                                    const std::string& plant, const std::string& scenario, int ticks) {
  return {"--profile", repoDir() + "/deploy/profiles/toro.yaml", "--bin-dir", binDir(), "--run-dir", run_dir,
          "--domain", std::to_string(domain), "--mode", "lockstep", "--ticks", std::to_string(ticks),
          "--scenario", scenario, "--set", "plant=" + plant, "--set", "controller=" + controller};
}

enum class Fault { kNone, kNanTorque, kInfTorque, kWrongSize, kFutureTick, kNegativeDamping, kStaleTick };

// Answers RobotState(k) with JointCommand(k): 2 N m on every joint, damping gains 3 N m s/rad; at
// `fault_tick` it sends the malformed variant instead, then valid commands again.
void commandPublisher(int domain, Fault fault, std::uint64_t fault_tick, std::atomic<bool>& stop) {
  toro::dds::Participant p("test_commander", domain);
  toro::dds::Notifier wake;
  auto states = p.makeReader<toro::msg::RobotState>(toro::dds::topics::kRobotState, "lockstep.periodic", &wake);
  auto commands = p.makeWriter<toro::msg::JointCommand>(toro::dds::topics::kJointCommand, "lockstep.periodic");
  toro::msg::RobotState s;
  toro::msg::JointCommand c;
  while (!stop) {
    wake.waitFor(20ms);
    while (states->take(s)) {
      const std::uint64_t k = s.header().tick();
      c.header() = s.header();
      c.torque().assign(27, 2.0);
      c.damping().assign(27, 3.0);
      c.mode(toro::msg::COMMAND_TORQUE);
      if (k == fault_tick) {
        switch (fault) {
          case Fault::kNanTorque: c.torque()[5] = std::numeric_limits<double>::quiet_NaN(); break;
          case Fault::kInfTorque: c.torque()[20] = -std::numeric_limits<double>::infinity(); break;
          case Fault::kWrongSize: c.torque().resize(26); break;
          case Fault::kFutureTick: c.header().tick(k + 5); break;
          case Fault::kNegativeDamping: c.damping()[0] = -1.0; break;
          case Fault::kStaleTick: c.header().tick(k - 3); break;
          case Fault::kNone: break;
        }
      }
      commands->write(c);
    }
  }
}

class MalformedCommand : public ::testing::TestWithParam<Fault> {};

std::string faultName(const ::testing::TestParamInfo<Fault>& info) {
  static const char* const names[] = {"None", "NanTorque", "InfTorque", "WrongSize",
                                      "FutureTick", "NegativeDamping", "StaleTick"};
  return names[static_cast<int>(info.param)];
}

TEST_P(MalformedCommand, TripsSafeModeAndOnlyDampingIsAppliedAfterwards) {
  constexpr int kTicks = 600;
  constexpr std::uint64_t kFaultTick = 300;
  const int domain = uniqueDomain(10 + static_cast<int>(GetParam()));
  const std::string run_dir = freshDir("bridge_malformed_" + std::to_string(static_cast<int>(GetParam())));
  std::atomic<bool> stop{false};
  std::thread commander(commandPublisher, domain, GetParam(), kFaultTick, std::ref(stop));
  Child launcher(launcherExe(), bridgeArgs(run_dir, domain, "none", "placeholder", "stand", kTicks),
                 run_dir + "/launcher.out");
  const auto code = launcher.wait(120s);
  stop = true;
  commander.join();
  ASSERT_TRUE(code.has_value());
  ASSERT_EQ(*code, 0) << readFile(run_dir + "/launcher.out");

  const auto rec = readRecording(run_dir + "/recording/bridge.csv");
  ASSERT_EQ(rec.rows.size(), static_cast<std::size_t>(kTicks));
  const int safe = rec.col("safe_reason");
  const std::uint32_t expected_reason =
      GetParam() == Fault::kStaleTick ? toro::msg::SAFE_COMMAND_TIMEOUT : toro::msg::SAFE_MALFORMED_COMMAND;
  for (std::size_t k = 0; k < rec.rows.size(); ++k) {
    const auto& row = rec.rows[k];
    const auto reason = static_cast<std::uint32_t>(row[static_cast<std::size_t>(safe)]);
    for (std::size_t j = 0; j < 27; ++j) {
      const double tau = row[static_cast<std::size_t>(rec.col("tau_applied_" + std::string(toro::kJointNames[j])))];
      const double qd = row[static_cast<std::size_t>(rec.col("qd_" + std::string(toro::kJointNames[j])))];
      ASSERT_TRUE(std::isfinite(tau)) << "tick " << k;
      if (k > 0 && k < kFaultTick) {
        ASSERT_EQ(reason, 0u) << "tick " << k;
        ASSERT_DOUBLE_EQ(tau, 2.0) << "tick " << k << " joint " << j << ": the valid command must be applied";
      } else if (k > kFaultTick) {
        ASSERT_TRUE(reason & expected_reason) << "tick " << k << " reason " << reason;
        ASSERT_NEAR(tau, -3.0 * qd, 1e-12) << "tick " << k << " joint " << j << ": only damping after the trip";
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, MalformedCommand,
                         ::testing::Values(Fault::kNanTorque, Fault::kInfTorque, Fault::kWrongSize, Fault::kFutureTick,
                                           Fault::kNegativeDamping, Fault::kStaleTick),
                         faultName);

// Killing the command publisher (the pd_hold fixture) trips safe mode within the lockstep command
// watchdog (500 ms, plus the 100 ms health period to observe it), and from then on the bridge applies
// only damping, also after the launcher has restarted the publisher (safe mode needs a re-arm).
TEST(BridgeSafeMode, KilledCommandPublisherTripsSafeModeWithinOneWatchdogPeriod) {
  const int domain = uniqueDomain(20);
  const std::string run_dir = freshDir("bridge_killed");
  auto args = bridgeArgs(run_dir, domain, "pd_hold", "placeholder", "stand", 0);
  args.insert(args.end(), {"--restart", "pd_hold"});
  Child launcher(launcherExe(), args, run_dir + "/launcher.out");
  toro::dds::Participant p("test_watch", domain);
  auto health = p.makeReader<toro::msg::ProcessHealth>(toro::dds::topics::kProcessHealth, toro::dds::kHealthProfile);
  toro::msg::ProcessHealth h;
  std::uint64_t tick = 0;
  toro::msg::ProcessState state = toro::msg::PROCESS_STARTING;
  auto poll = [&] {
    while (health->take(h)) {
      if (h.process().to_string() == "sim_bridge") {
        tick = h.last_tick();
        state = h.state();
      }
    }
  };
  const auto start = std::chrono::steady_clock::now();
  while (tick < 500 && std::chrono::steady_clock::now() - start < 30s) {
    poll();
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_GE(tick, 500u) << "the bridge did not run; see " << run_dir;
  ASSERT_EQ(state, toro::msg::PROCESS_RUNNING);
  const auto pid = readPid(run_dir + "/pids/pd_hold.pid");
  ASSERT_TRUE(pid.has_value());
  const auto killed_at = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(*pid, SIGKILL), 0);
  while (state != toro::msg::PROCESS_SAFE && std::chrono::steady_clock::now() - killed_at < 5s) {
    poll();
    std::this_thread::sleep_for(5ms);
  }
  const auto to_safe = std::chrono::steady_clock::now() - killed_at;
  ASSERT_EQ(state, toro::msg::PROCESS_SAFE);
  EXPECT_LT(to_safe, 500ms + 100ms + 400ms) << "safe mode took longer than one watchdog period (+ reporting)";
  // The launcher restarts pd_hold after 1 s; wait until its commands drive the ticks again (in lockstep
  // without commands the bridge only advances once per 500 ms watchdog period).
  const std::uint64_t safe_tick = tick;
  const auto wait_start = std::chrono::steady_clock::now();
  while (tick < safe_tick + 100 && std::chrono::steady_clock::now() - wait_start < 20s) {
    poll();
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GE(tick, safe_tick + 100) << "the restarted publisher did not drive the chain again";
  launcher.signal(SIGINT);
  ASSERT_TRUE(launcher.wait(30s).has_value());

  const auto rec = readRecording(run_dir + "/recording/bridge.csv");
  ASSERT_GT(rec.rows.size(), 500u);
  const int safe = rec.col("safe_reason");
  std::size_t first_safe = rec.rows.size();
  for (std::size_t k = 0; k < rec.rows.size(); ++k) {
    if (rec.rows[k][static_cast<std::size_t>(safe)] != 0) {
      first_safe = k;
      break;
    }
  }
  ASSERT_LT(first_safe, rec.rows.size()) << "the recording shows no safe mode";
  EXPECT_TRUE(static_cast<std::uint32_t>(rec.rows[first_safe][static_cast<std::size_t>(safe)]) &
              toro::msg::SAFE_COMMAND_TIMEOUT);
  ASSERT_GT(rec.rows.size() - first_safe, 10u) << "the restarted publisher's ticks must be in the recording too";
  const double kd_knee = 0.1 * 165.0;  // pd_hold's damping gain for r_knee (kd_per_effort * effort)
  const int tau_knee = rec.col("tau_applied_r_knee"), qd_knee = rec.col("qd_r_knee");
  for (std::size_t k = first_safe; k < rec.rows.size(); ++k) {
    const double expected = std::clamp(-kd_knee * rec.rows[k][static_cast<std::size_t>(qd_knee)], -50.0, 50.0);
    ASSERT_NEAR(rec.rows[k][static_cast<std::size_t>(tau_knee)], expected, 1e-9)
        << "tick " << k << ": only damping after the trip, even once commands flow again";
  }
}

// The PD + gravity TEST FIXTURE keeps the Bullet robot in its nominal standing posture for 10 s through
// the real processes (lockstep): the pelvis stays within 1 cm and, at rest, the measured sole wrenches
// carry the robot's weight within 1 %.
TEST(BridgeBullet, PdFixtureHoldsTheNominalStandingPostureForTenSeconds) {
  constexpr int kTicks = 10000;
  const std::string run_dir = freshDir("bridge_pd_stand");
  Child launcher(launcherExe(), bridgeArgs(run_dir, uniqueDomain(21), "pd_hold", "bullet", "stand", kTicks),
                 run_dir + "/launcher.out");
  const auto code = launcher.wait(240s);
  ASSERT_TRUE(code.has_value());
  ASSERT_EQ(*code, 0) << readFile(run_dir + "/launcher.out");
  const auto rec = readRecording(run_dir + "/recording/bridge.csv");
  ASSERT_EQ(rec.rows.size(), static_cast<std::size_t>(kTicks));
  const int bx = rec.col("gt_base_x"), by = rec.col("gt_base_y"), bz = rec.col("gt_base_z");
  ASSERT_GE(bx, 0) << "no ground truth in the recording: is the Bullet plant running?";
  const auto& r0 = rec.rows.front();
  double max_dev = 0;
  for (const auto& r : rec.rows) {
    const double d = std::hypot(r[static_cast<std::size_t>(bx)] - r0[static_cast<std::size_t>(bx)],
                                r[static_cast<std::size_t>(by)] - r0[static_cast<std::size_t>(by)],
                                r[static_cast<std::size_t>(bz)] - r0[static_cast<std::size_t>(bz)]);
    max_dev = std::max(max_dev, d);
  }
  EXPECT_LT(max_dev, 0.01) << "the pelvis left its 1 cm ball";
  double fz = 0;
  const int rf = rec.col("r_sole_fz"), lf = rec.col("l_sole_fz");
  for (std::size_t k = rec.rows.size() - 1000; k < rec.rows.size(); ++k) {
    fz += rec.rows[k][static_cast<std::size_t>(rf)] + rec.rows[k][static_cast<std::size_t>(lf)];
  }
  fz /= 1000.0;
  const double weight = 79.2 * 9.81;
  EXPECT_NEAR(fz, weight, 0.01 * weight) << "sole wrenches must carry the robot's weight at rest";
  const auto bridge = readHealthReport(run_dir, "sim_bridge");
  EXPECT_EQ(bridge.safe_reason, 0u) << bridge.message;
}

}  // namespace
