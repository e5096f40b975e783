// Multi-process integration tests of the backbone: the real executables started through the deploy
// launcher on the test's own DDS domain.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <thread>

#include "harness.hpp"
#include "health_watcher.hpp"
#include "toro/dds/types.hpp"

using namespace std::chrono_literals;
using namespace toro::test;

namespace {

const std::vector<std::string> kStages = {"state_estimator", "dcm_planner", "cam_optimizer", "wbc"};

// The backbone tests run the PLACEHOLDER plant: they test the plumbing, not the physics, and stay fast.
// `command_delay` < 0: the profile's lockstep_command_delay.
std::vector<std::string> launchArgs(const std::string& run_dir, int domain, const std::string& mode,
                                    int ticks, const std::string& plant = "placeholder",
                                    int command_delay = -1) {
  std::vector<std::string> args{"--profile",  repoDir() + "/deploy/profiles/toro.yaml",
                                "--bin-dir",  binDir(),
                                "--run-dir",  run_dir,
                                "--domain",   std::to_string(domain),
                                "--mode",     mode,
                                "--ticks",    std::to_string(ticks),
                                "--scenario", "stand",
                                "--set",      "plant=" + plant};
  if (command_delay >= 0)
    args.insert(args.end(), {"--set", "lockstep_command_delay=" + std::to_string(command_delay)});
  return args;
}

// (a) + (c): a tick travels bridge -> estimator -> planner -> CAM -> wbc -> bridge in lockstep, thousands
// of times, with nothing lost and no deadline missed anywhere.
// With either lockstep command delay (toro/bridge/core.hpp): 0, the step of tick k applies the command of
// tick k; 1, that of tick k-1 (the plant steps while the chain computes).
class ChainLockstep : public ::testing::TestWithParam<int> {};

TEST_P(ChainLockstep, TicksTravelTheWholeChainWithNothingLost) {
  constexpr int kTicks = 3000;
  const int delay = GetParam();
  const std::string run_dir = freshDir("chain_lockstep_delay" + std::to_string(delay));
  Child launcher(launcherExe(),
                 launchArgs(run_dir, uniqueDomain(1 + 40 * delay), "lockstep", kTicks, "placeholder", delay),
                 run_dir + "/launcher.out");
  const auto code = launcher.wait(120s);
  ASSERT_TRUE(code.has_value()) << "launcher did not finish; see " << run_dir;
  ASSERT_EQ(*code, 0) << readFile(run_dir + "/launcher.out");

  const auto bridge = readHealthReport(run_dir, "sim_bridge");
  ASSERT_TRUE(bridge.found) << "no health report from sim_bridge in " << run_dir;
  EXPECT_EQ(bridge.last_tick, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(bridge.safe_reason, 0u) << bridge.message;
  EXPECT_NE(bridge.message.find("watchdog=0"), std::string::npos)
      << "the bridge timed out on a tick: " << bridge.message;
  EXPECT_NE(bridge.message.find("late=0"), std::string::npos) << bridge.message;
  // The answer to the last state would drive a step the run does not take (with the delay).
  EXPECT_EQ(bridge.readers.at("toro/joint_command").samples, static_cast<std::uint64_t>(kTicks - delay))
      << "one JointCommand per tick, none lost, none duplicated";
  const auto timing = readRecording(run_dir + "/recording/bridge_timing.csv");
  ASSERT_EQ(timing.rows.size(), static_cast<std::size_t>(kTicks));
  const int tick_col = timing.col("tick"), command_col = timing.col("command_tick");
  ASSERT_GE(command_col, 0);
  for (std::size_t k = static_cast<std::size_t>(delay); k < timing.rows.size(); ++k) {
    ASSERT_EQ(timing.rows[k][static_cast<std::size_t>(command_col)] + delay,
              timing.rows[k][static_cast<std::size_t>(tick_col)])
        << "the step of tick " << k << " did not apply the command of tick k - " << delay;
  }
  for (const auto& stage : kStages) {
    const auto h = readHealthReport(run_dir, stage);
    ASSERT_TRUE(h.found) << "no health report from " << stage;
    EXPECT_EQ(h.ticks_processed, static_cast<std::uint64_t>(kTicks))
        << stage << " computed every tick exactly once";
    EXPECT_EQ(h.last_tick, static_cast<std::uint64_t>(kTicks - 1)) << stage;
    for (const auto& [topic, c] : h.readers) {
      EXPECT_EQ(c.deadline_missed, 0u) << "false deadline miss: " << stage << " reading " << topic;
    }
    for (const auto& [topic, c] : h.writers) {
      if (topic != "toro/process_health") {
        EXPECT_EQ(c.samples, static_cast<std::uint64_t>(kTicks))
            << stage << " wrote " << topic << " once per tick";
      }
    }
  }
  // Every process left its log in the run folder.
  for (const auto& p : {"sim_bridge", "state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) {
    EXPECT_TRUE(std::filesystem::exists(run_dir + "/logs/" + std::string(p) + ".log")) << p;
  }
}

INSTANTIATE_TEST_SUITE_P(CommandDelay, ChainLockstep, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return "delay" + std::to_string(i.param);
                         });

// Lockstep runs are deterministic: the same scenario twice gives byte-identical recordings, whatever
// the scheduling of the five processes was; with the one-tick command delay too, where the plant steps
// while the chain computes.
struct DeterminismCase {
  std::string name, plant;
  int command_delay;
};
class ChainDeterminism : public ::testing::TestWithParam<DeterminismCase> {};

TEST_P(ChainDeterminism, LockstepRecordingsAreBitIdentical) {
  const DeterminismCase& c = GetParam();
  std::string recordings[2];
  for (int run = 0; run < 2; ++run) {
    const std::string run_dir = freshDir("chain_determinism_" + c.name + std::to_string(run));
    Child launcher(launcherExe(),
                   launchArgs(run_dir, uniqueDomain(4 + run + 50 * c.command_delay), "lockstep", 1500,
                              c.plant, c.command_delay),
                   run_dir + "/launcher.out");
    const auto code = launcher.wait(120s);
    ASSERT_TRUE(code.has_value());
    ASSERT_EQ(*code, 0) << readFile(run_dir + "/launcher.out");
    recordings[run] = readFile(run_dir + "/recording/bridge.csv");
  }
  ASSERT_GT(recordings[0].size(), 100000u) << "the bridge recorded nothing";
  EXPECT_EQ(std::count(recordings[0].begin(), recordings[0].end(), '\n'), 1501);
  EXPECT_TRUE(recordings[0] == recordings[1]) << "two lockstep runs of the same scenario differ";
}

INSTANTIATE_TEST_SUITE_P(Plants, ChainDeterminism,
                         ::testing::Values(DeterminismCase{"placeholder", "placeholder", 0},
                                           DeterminismCase{"bullet", "bullet", 0},
                                           DeterminismCase{"bullet_delay1", "bullet", 1}),
                         [](const ::testing::TestParamInfo<DeterminismCase>& i) { return i.param.name; });

// Realtime mode: the bridge ticks on the wall clock and the chain keeps up. On a loaded 2-core machine
// individual ticks can be late (that is what the watchdog is for), so this checks that the chain ran at
// the wall-clock rate and answered most ticks, not that no tick was ever late.
TEST(ChainIntegration, RealtimeChainFollowsTheWallClock) {
  constexpr int kTicks = 2000;
  const std::string run_dir = freshDir("chain_realtime");
  const auto t0 = std::chrono::steady_clock::now();
  Child launcher(launcherExe(), launchArgs(run_dir, uniqueDomain(3), "realtime", kTicks),
                 run_dir + "/launcher.out");
  const auto code = launcher.wait(60s);
  ASSERT_TRUE(code.has_value());
  ASSERT_EQ(*code, 0) << readFile(run_dir + "/launcher.out");
  const auto bridge = readHealthReport(run_dir, "sim_bridge");
  ASSERT_TRUE(bridge.found);
  EXPECT_EQ(bridge.last_tick, static_cast<std::uint64_t>(kTicks));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(wall, kTicks * 1e-3) << "realtime ticks must not run faster than 1 kHz";
  const auto wbc = readHealthReport(run_dir, "wbc");
  EXPECT_GT(wbc.ticks_processed, static_cast<std::uint64_t>(kTicks / 2)) << "the wbc answered too few ticks";
  EXPECT_GT(bridge.readers.at("toro/joint_command").samples, static_cast<std::uint64_t>(kTicks / 2));
  // Realtime takes a command at the start of the cycle after the state's; its arrival (Fast DDS's
  // reception stamp, mapped onto CLOCK_MONOTONIC) comes between the state's publication and that.
  const auto timing = readRecording(run_dir + "/recording/bridge_timing.csv");
  const int fresh_col = timing.col("fresh_command"), latency_col = timing.col("latency_us"),
            arrival_col = timing.col("arrival_us");
  ASSERT_GE(arrival_col, 0) << "bridge_timing.csv has no arrival_us";
  std::size_t fresh = 0, ordered = 0;
  for (const auto& row : timing.rows) {
    if (row[static_cast<std::size_t>(fresh_col)] == 0) continue;
    ++fresh;
    const double arrival = row[static_cast<std::size_t>(arrival_col)];
    ordered += arrival > 0 && arrival <= row[static_cast<std::size_t>(latency_col)] + 1.0;
  }
  ASSERT_GT(fresh, 100u) << "too few fresh commands to check";  // the rate is checked above (samples)
  EXPECT_EQ(ordered, fresh) << "a command that arrived before its state or after the bridge took it";
}

// (b): killing the planner makes its consumer report missed deadlines and the bridge enter safe mode;
// the launcher restarts it, the chain resumes, and an explicit re-arm takes the bridge out of safe mode.
TEST(ChainIntegration, KillingAStageTripsSafeModeAndRestartResumesTheChain) {
  const int domain = uniqueDomain(2);
  const std::string run_dir = freshDir("chain_kill");
  auto args = launchArgs(run_dir, domain, "lockstep", 0);
  args.insert(args.end(), {"--restart", "dcm_planner"});
  Child launcher(launcherExe(), args, run_dir + "/launcher.out");
  HealthWatcher watch("integration_test", domain);

  auto bridge_tick = [&] { return watch.get("sim_bridge") ? watch.get("sim_bridge")->last_tick() : 0; };
  auto bridge_state = [&] {
    return watch.get("sim_bridge") ? watch.get("sim_bridge")->state() : toro::msg::PROCESS_STARTING;
  };
  ASSERT_TRUE(watch.waitFor([&] { return bridge_tick() > 500; }, 30s))
      << "chain did not start; see " << run_dir;
  ASSERT_EQ(bridge_state(), toro::msg::PROCESS_RUNNING);

  const auto planner_pid = readPid(run_dir + "/pids/dcm_planner.pid");
  ASSERT_TRUE(planner_pid.has_value()) << "launcher wrote no pid file for dcm_planner";
  ASSERT_EQ(kill(*planner_pid, SIGKILL), 0);

  // The bridge's command watchdog (500 ms) trips safe mode, and the CAM optimizer's reader of the
  // planner's topic misses its deadline (1 s in lockstep).
  ASSERT_TRUE(watch.waitFor([&] { return bridge_state() == toro::msg::PROCESS_SAFE; }, 5s));
  EXPECT_TRUE(watch.get("sim_bridge")->safe_reason() & toro::msg::SAFE_COMMAND_TIMEOUT);
  EXPECT_TRUE(
      watch.waitFor([&] { return watch.readerMisses("cam_optimizer", "toro/planner_command") > 0; }, 5s))
      << "the consumer of the killed process reported no missed deadline";

  // The launcher restarts the planner; the chain resumes at full rate while the bridge stays safe.
  ASSERT_TRUE(watch.waitFor(
      [&] {
        const auto p = readPid(run_dir + "/pids/dcm_planner.pid");
        return p && *p != *planner_pid && processAlive(*p);
      },
      10s))
      << "dcm_planner was not restarted";
  std::uint64_t t0 = 0;
  ASSERT_TRUE(watch.waitFor(
      [&] { return watch.get("dcm_planner") && watch.get("dcm_planner")->pid() != *planner_pid; }, 10s));
  t0 = bridge_tick();
  ASSERT_TRUE(watch.waitFor([&] { return bridge_tick() > t0 + 300; }, 10s)) << "the chain did not resume";
  EXPECT_EQ(bridge_state(), toro::msg::PROCESS_SAFE) << "safe mode must be left only by an explicit re-arm";

  watch.request(toro::msg::OP_REARM);
  ASSERT_TRUE(watch.waitFor([&] { return bridge_state() == toro::msg::PROCESS_RUNNING; }, 5s));
  EXPECT_EQ(watch.get("sim_bridge")->safe_reason(), 0u);

  launcher.signal(SIGINT);
  const auto code = launcher.wait(20s);
  ASSERT_TRUE(code.has_value());
  EXPECT_TRUE(*code == 0 || *code == 130) << "launcher exit " << *code;
  for (const auto& p : {"sim_bridge", "state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) {
    const auto pid = readPid(run_dir + "/pids/" + std::string(p) + ".pid");
    if (pid) {
      EXPECT_FALSE(processAlive(*pid)) << p << " still running after the launcher stopped";
    }
  }
}

}  // namespace
