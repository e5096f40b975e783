// The bridge core with a fake back-end: what reaches the actuators after valid, malformed, late and
// missing commands, the sticky safe-mode latch and its re-arm, the lockstep resend and timeout, and
// the realtime watchdog on the command's header tick.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "toro/bridge/core.hpp"

namespace {

using namespace toro::bridge;
using Kind = TickOutput::Kind;

constexpr std::size_t kJoints = 3;
constexpr std::int64_t kMs = 1'000'000;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Records every output it is asked to apply (copies of the spans), as an actuator would see it.
class FakeBackend final : public BridgeBackend {
 public:
  struct Applied {
    Kind kind;
    std::vector<double> torque, damping;
    std::uint32_t reasons;
  };
  std::size_t numJoints() const noexcept override { return kJoints; }
  double period() const noexcept override { return 0.001; }
  bool stepped() const noexcept override { return true; }
  bool skipsMissedCycles() const noexcept override { return false; }
  void applyOutput(const TickOutput& out, BridgeContext&) noexcept override {
    applied.push_back({out.kind,
                       {out.torque.begin(), out.torque.end()},
                       {out.damping.begin(), out.damping.end()},
                       out.safe_reasons});
  }
  void readState(SensorReadout&) const noexcept override {}
  double stateTime(std::uint64_t) const noexcept override { return 0.0; }
  bool rearm() override { return faults_cleared; }

  std::vector<Applied> applied;
  bool faults_cleared = true;
};

class NullContext final : public BridgeContext {
 public:
  std::uint64_t tick() const noexcept override { return 0; }
  std::uint32_t safeReasons() const noexcept override { return 0; }
  void trip(std::uint32_t) noexcept override {}
  std::int64_t cycleStartNs() const noexcept override { return 0; }
  void restartCycleClock(std::int64_t) noexcept override {}
  void publishState(std::uint64_t, std::span<const double>) noexcept override {}
  void recordState(double, const SensorReadout&, std::span<const double>,
                   std::span<const double>) noexcept override {}
};

CoreSettings lockstepSettings() {
  CoreSettings s;
  s.lockstep = true;
  s.resend_ns = 100 * kMs;
  s.command_timeout_ns = 500 * kMs;
  s.startup_timeout_ns = 2000 * kMs;
  s.default_damping = 20.0;
  s.lockstep_command_delay = 0;
  return s;
}

CoreSettings delayedLockstepSettings() {
  CoreSettings s = lockstepSettings();
  s.lockstep_command_delay = 1;
  return s;
}

CoreSettings realtimeSettings() {
  CoreSettings s = lockstepSettings();
  s.lockstep = false;
  s.realtime_max_lag = 3;
  return s;
}

struct Cmd {
  std::vector<double> torque = std::vector<double>(kJoints, 2.0);
  std::vector<double> damping = std::vector<double>(kJoints, 3.0);
  bool damping_mode = false;
  CommandView view(std::uint64_t tick) const { return {torque, damping, tick, damping_mode, 0}; }
};

class CoreTest : public ::testing::Test {
 protected:
  FakeBackend backend;
  NullContext ctx;
  // One cycle at the core's tick, then the next tick.
  void runCycle(BridgeCore& core, bool stopping = false) {
    core.cycle(stopping, ctx);
    core.advance();
  }
};

TEST_F(CoreTest, ValidCommandIsAppliedAsSent) {
  BridgeCore core("test", lockstepSettings(), backend);
  Cmd c;
  c.torque = {1.0, -2.0, 3.5};
  ASSERT_EQ(core.offer(c.view(0), 0), Intake::kApplied);
  runCycle(core);
  ASSERT_EQ(backend.applied.size(), 1u);
  EXPECT_EQ(backend.applied[0].kind, Kind::kCommand);
  EXPECT_EQ(backend.applied[0].torque, (std::vector<double>{1.0, -2.0, 3.5}));
  EXPECT_EQ(backend.applied[0].reasons, 0u);
}

// State -> torque is timed twice: to the bridge taking the command (offer's now) and to its arrival
// (the transport's delivery), both from the state's publication stamp the command carries.
TEST_F(CoreTest, CommandLatencyIsTimedToItsTakingAndToItsArrival) {
  BridgeCore core("test", lockstepSettings(), backend);
  Cmd c;
  CommandView v = c.view(0);
  v.bridge_stamp_ns = 1'000'000;
  v.arrival_ns = 1'300'000;
  ASSERT_EQ(core.offer(v, 1'950'000), Intake::kApplied);
  EXPECT_EQ(core.commandLatencyNs(), 950'000);
  EXPECT_EQ(core.commandArrivalNs(), 300'000);
  runCycle(core);
  v = c.view(1);
  v.bridge_stamp_ns = 2'000'000;
  v.arrival_ns = 0;  // unknown
  ASSERT_EQ(core.offer(v, 2'400'000), Intake::kApplied);
  EXPECT_EQ(core.commandLatencyNs(), 400'000);
  EXPECT_EQ(core.commandArrivalNs(), -1);
}

TEST_F(CoreTest, BeforeAnyCommandOnlyTheSafeOutputWithTheDefaultDamping) {
  BridgeCore core("test", lockstepSettings(), backend);
  runCycle(core);
  ASSERT_EQ(backend.applied.size(), 1u);
  EXPECT_EQ(backend.applied[0].kind, Kind::kSafeState);
  EXPECT_EQ(backend.applied[0].damping, std::vector<double>(kJoints, 20.0));
}

// Every malformed variant trips MALFORMED_COMMAND and none of its values is kept: the safe output
// afterwards carries the gains of the last valid command, never the bad ones.
TEST_F(CoreTest, MalformedCommandTripsSafeModeAndIsNeverApplied) {
  struct Case {
    const char* name;
    void (*spoil)(Cmd&);
    std::uint64_t tick_offset;
  };
  const std::vector<Case> cases = {
      {"nan torque", [](Cmd& c) { c.torque[1] = kNan; }, 0},
      {"inf torque", [](Cmd& c) { c.torque[2] = -kInf; }, 0},
      {"nan damping", [](Cmd& c) { c.damping[2] = kNan; }, 0},
      {"wrong size", [](Cmd& c) { c.torque.resize(kJoints - 1); }, 0},
      {"negative damping", [](Cmd& c) { c.damping[0] = -1.0; }, 0},
      {"damping too large", [](Cmd& c) { c.damping[0] = 1e6; }, 0},
      {"future tick", [](Cmd&) {}, 5},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    FakeBackend be;
    BridgeCore core("test", lockstepSettings(), be);
    Cmd good;
    ASSERT_EQ(core.offer(good.view(0), 0), Intake::kApplied);
    core.cycle(false, ctx);
    core.advance();
    Cmd bad;  // distinguishable from the good command wherever it is not spoilt
    bad.torque.assign(kJoints, 9.0);
    bad.damping.assign(kJoints, 7.0);
    k.spoil(bad);
    EXPECT_EQ(core.offer(bad.view(core.tick() + k.tick_offset), 0), Intake::kMalformed);
    EXPECT_TRUE(core.safety().reasons() & kSafeMalformedCommand);
    EXPECT_EQ(core.malformedCommands(), 1u);
    core.cycle(false, ctx);
    ASSERT_EQ(be.applied.size(), 2u);
    EXPECT_EQ(be.applied[1].kind, Kind::kSafeState);
    EXPECT_EQ(be.applied[1].torque, std::vector<double>(kJoints, 2.0)) << "the bad torques were copied";
    EXPECT_EQ(be.applied[1].damping, std::vector<double>(kJoints, 3.0)) << "the bad gains were copied";
  }
}

TEST_F(CoreTest, SafeModeIsStickyUntilRearm) {
  BridgeCore core("test", lockstepSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  core.requestSafeMode();
  runCycle(core);
  // Valid commands keep coming: the latch holds, only damping is applied.
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(core.offer(c.view(core.tick()), 0), Intake::kApplied);
    runCycle(core);
  }
  for (const auto& a : backend.applied) {
    EXPECT_EQ(a.kind, Kind::kSafeState);
    EXPECT_EQ(a.reasons, static_cast<std::uint32_t>(kSafeOperator));
  }
  EXPECT_TRUE(core.requestRearm());
  EXPECT_FALSE(core.safety().safe());
  EXPECT_EQ(core.safety().rearmCount(), 1u);
  core.offer(c.view(core.tick()), 0);
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kCommand);
}

TEST_F(CoreTest, RearmRefusedWhileTheBackendFaultIsPresent) {
  BridgeCore core("test", realtimeSettings(), backend);
  core.safety().trip(kSafeDriveFault);
  backend.faults_cleared = false;
  EXPECT_FALSE(core.requestRearm());
  EXPECT_TRUE(core.safety().reasons() & kSafeDriveFault);
  EXPECT_EQ(core.safety().rearmCount(), 0u);
  backend.faults_cleared = true;
  EXPECT_TRUE(core.requestRearm());
  EXPECT_FALSE(core.safety().safe());
}

TEST_F(CoreTest, DampingModeUsesTheSendersGainsAndWithoutGainsTheSafeOutput) {
  BridgeCore core("test", realtimeSettings(), backend);
  Cmd c;
  c.damping_mode = true;
  c.damping = {4.0, 5.0, 6.0};
  core.offer(c.view(0), 0);
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kSenderDamping);
  EXPECT_EQ(backend.applied.back().damping, (std::vector<double>{4.0, 5.0, 6.0}));
  c.damping.clear();
  core.offer(c.view(core.tick()), 0);
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kSafeState);
  runCycle(core, true);  // stopping: never the sender's output
  EXPECT_EQ(backend.applied.back().kind, Kind::kSafeState);
}

TEST_F(CoreTest, LockstepResendsWhileWaitingThenTimesOutIntoSafeMode) {
  BridgeCore core("test", lockstepSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  EXPECT_EQ(core.lockstepStep(true, 0), LockstepAction::kAdvance);
  runCycle(core);
  core.startWaiting(1000 * kMs);
  EXPECT_EQ(core.lockstepStep(false, 1050 * kMs), LockstepAction::kWait);
  EXPECT_EQ(core.lockstepStep(false, 1101 * kMs), LockstepAction::kResend);
  EXPECT_EQ(core.lockstepStep(false, 1150 * kMs), LockstepAction::kWait) << "resend period restarts";
  EXPECT_EQ(core.lockstepStep(false, 1202 * kMs), LockstepAction::kResend);
  EXPECT_FALSE(core.safety().safe());
  EXPECT_EQ(core.lockstepStep(false, 1501 * kMs), LockstepAction::kAdvance);
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeCommandTimeout));
  EXPECT_EQ(core.watchdogTrips(), 1u);
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kSafeState);
}

TEST_F(CoreTest, LockstepStartupTimeoutBeforeTheFirstCommand) {
  BridgeCore core("test", lockstepSettings(), backend);
  core.startWaiting(0);
  EXPECT_NE(core.lockstepStep(false, 1000 * kMs), LockstepAction::kAdvance)
      << "command timeout is not the first's";
  EXPECT_EQ(core.lockstepStep(false, 2001 * kMs), LockstepAction::kAdvance);
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeStartup));
}

// Lockstep: an answer for a tick already passed is late (counted), not malformed, and not applied.
TEST_F(CoreTest, LockstepLateAnswerIsIgnored) {
  BridgeCore core("test", lockstepSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  runCycle(core);
  runCycle(core);
  c.torque.assign(kJoints, 9.0);
  EXPECT_EQ(core.offer(c.view(0), 0), Intake::kLate);
  EXPECT_EQ(core.lateCommands(), 1u);
  EXPECT_FALSE(core.safety().safe());
  runCycle(core);
  EXPECT_EQ(backend.applied.back().torque, std::vector<double>(kJoints, 2.0));
}

// Lockstep with a one-tick command delay: the step of tick k applies the command of tick k-1, the first
// command drives the first two steps, and nothing older than the previous tick's command is taken.
TEST_F(CoreTest, LockstepCommandDelayStepsWithThePreviousTicksCommand) {
  BridgeCore core("test", delayedLockstepSettings(), backend);
  core.startWaiting(0);
  EXPECT_EQ(core.lockstepStep(false, 1 * kMs), LockstepAction::kWait) << "nothing to step with yet";
  Cmd c;
  c.torque.assign(kJoints, 1.0);
  ASSERT_EQ(core.offer(c.view(0), 0), Intake::kApplied);
  EXPECT_EQ(core.lockstepStep(true, 2 * kMs), LockstepAction::kAdvance);
  runCycle(core);  // tick 0 with command 0
  core.startWaiting(3 * kMs);
  EXPECT_EQ(core.lockstepStep(false, 3 * kMs), LockstepAction::kAdvance) << "tick 1 is command 0's too";
  runCycle(core);  // tick 1 with command 0
  core.startWaiting(4 * kMs);
  EXPECT_EQ(core.lockstepStep(false, 4 * kMs), LockstepAction::kWait) << "tick 2 waits for command 1";
  for (std::uint64_t k = 1; k <= 3; ++k) {
    c.torque.assign(kJoints, 1.0 + static_cast<double>(k));
    ASSERT_EQ(core.offer(c.view(k), 0), Intake::kApplied) << "command " << k << " at tick " << core.tick();
    EXPECT_EQ(core.lockstepStep(true, 5 * kMs), LockstepAction::kAdvance);
    runCycle(core);
    core.startWaiting(5 * kMs);
    EXPECT_EQ(core.lockstepStep(false, 5 * kMs), LockstepAction::kWait);
  }
  ASSERT_EQ(backend.applied.size(), 5u);
  const std::vector<double> applied_first{1.0, 1.0, 2.0, 3.0, 4.0};
  for (std::size_t k = 0; k < applied_first.size(); ++k) {
    EXPECT_EQ(backend.applied[k].kind, Kind::kCommand);
    EXPECT_EQ(backend.applied[k].torque[0], applied_first[k]) << "tick " << k;
  }
  EXPECT_EQ(core.tick(), 5u);
  c.torque.assign(kJoints, 9.0);
  EXPECT_EQ(core.offer(c.view(3), 0), Intake::kLate) << "tick 5 applies command 4; 3 is two ticks old";
  EXPECT_EQ(core.lateCommands(), 1u);
  EXPECT_FALSE(core.safety().safe());
  EXPECT_EQ(core.offer(c.view(7), 0), Intake::kMalformed) << "a command for a tick not yet published";
}

// The delay changes only which command a step takes: a missing one still times out into safe mode.
TEST_F(CoreTest, LockstepCommandDelayStillTimesOut) {
  BridgeCore core("test", delayedLockstepSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  runCycle(core);
  runCycle(core);
  core.startWaiting(1000 * kMs);
  EXPECT_EQ(core.lockstepStep(false, 1101 * kMs), LockstepAction::kResend);
  EXPECT_EQ(core.lockstepStep(false, 1501 * kMs), LockstepAction::kAdvance);
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeCommandTimeout));
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kSafeState);
}

TEST_F(CoreTest, RealtimeWatchdogTripsWhenTheCommandTickLags) {
  BridgeCore core("test", realtimeSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  for (int k = 0; k < 3; ++k) {
    runCycle(core);
    core.realtimeWatchdog(0);
  }
  EXPECT_EQ(core.tick(), 3u);
  EXPECT_FALSE(core.safety().safe()) << "a lag of max_lag ticks is allowed";
  runCycle(core);
  core.realtimeWatchdog(0);
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeCommandTimeout));
  EXPECT_EQ(core.watchdogTrips(), 1u);
  // A fresh command does not leave safe mode.
  core.offer(c.view(core.tick()), 0);
  runCycle(core);
  EXPECT_EQ(backend.applied.back().kind, Kind::kSafeState);
}

TEST_F(CoreTest, RealtimeStaleCommandIsLateNotMalformedAndNeverApplied) {
  BridgeCore core("test", realtimeSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  for (int k = 0; k < 10; ++k) runCycle(core);
  Cmd stale;
  stale.torque.assign(kJoints, 9.0);
  EXPECT_EQ(core.offer(stale.view(core.tick() - 4), 0), Intake::kLate);
  EXPECT_EQ(core.malformedCommands(), 0u);
  EXPECT_EQ(core.lastCommandTick(), 0u) << "a stale command must not re-arm the watchdog";
  EXPECT_EQ(core.offer(stale.view(core.tick() - 3), 0), Intake::kApplied) << "within the lag";
}

TEST_F(CoreTest, RealtimeStartupTimeout) {
  BridgeCore core("test", realtimeSettings(), backend);
  core.realtimeWatchdog(1999 * kMs);
  EXPECT_FALSE(core.safety().safe());
  core.realtimeWatchdog(2001 * kMs);
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeStartup));
}

// After a re-arm the watchdog counts from the re-arm tick: an old command tick must not trip it again
// at once.
TEST_F(CoreTest, RearmRestartsTheRealtimeWatchdogFromTheCurrentTick) {
  BridgeCore core("test", realtimeSettings(), backend);
  Cmd c;
  core.offer(c.view(0), 0);
  for (int k = 0; k < 10; ++k) runCycle(core);
  core.realtimeWatchdog(0);
  ASSERT_TRUE(core.safety().safe());
  ASSERT_TRUE(core.requestRearm());
  core.realtimeWatchdog(0);
  EXPECT_FALSE(core.safety().safe());
}

TEST_F(CoreTest, DeadlineMissCountsOnlyAfterTheFirstCommand) {
  BridgeCore core("test", realtimeSettings(), backend);
  core.deadlineMissed();
  EXPECT_FALSE(core.safety().safe());
  Cmd c;
  core.offer(c.view(0), 0);
  core.deadlineMissed();
  EXPECT_EQ(core.safety().reasons(), static_cast<std::uint32_t>(kSafeDeadlineMissed));
}

// The realtime cycle clock after an overrun: caught up, the missed cycles come back to back (the chain
// cannot answer them); skipped, one late cycle at once, then the grid again a period later.
TEST(CycleClock, AnOverrunSkipsTheMissedCyclesInsteadOfBurstingThem) {
  constexpr std::int64_t kPeriod = 1'000'000;
  bool skipped = true;
  EXPECT_EQ(nextCycleStart(0, 400'000, kPeriod, true, &skipped), kPeriod) << "on time: a period later";
  EXPECT_FALSE(skipped);
  EXPECT_EQ(nextCycleStart(0, 1'600'000, kPeriod, true, &skipped), kPeriod)
      << "less than a period late: that cycle runs late, nothing is skipped";
  EXPECT_FALSE(skipped);
  // The cycle that started at 0 ended 2.6 periods later (a stall): cycles 1 and 2 are gone.
  const std::int64_t next = nextCycleStart(0, 2'600'000, kPeriod, true, &skipped);
  EXPECT_TRUE(skipped);
  EXPECT_EQ(next, 2 * kPeriod) << "the last start gone: it runs at once";
  EXPECT_EQ(nextCycleStart(next, 2'700'000, kPeriod, true, &skipped), 3 * kPeriod) << "then the grid again";
  EXPECT_FALSE(skipped);
  // Caught up: the two missed starts are both past when the stalled cycle ends: back to back, 0.2 ms apart.
  std::int64_t t = 0;
  int back_to_back = 0;
  for (std::int64_t now = 2'600'000; (t = nextCycleStart(t, now, kPeriod, false, &skipped)) < now;
       now += 200'000)
    ++back_to_back;
  EXPECT_EQ(back_to_back, 2) << "the test back-ends' catch-up: what the simulator did before";
}

TEST(CoreSettingsTest, SharedKeysParsedAndBadValuesNameTheFlag) {
  CoreSettings s;
  toro::Settings settings("test_bridge");
  addCoreSettings(settings, s);
  settings.apply({"realtime_max_lag=7", "startup_timeout_ms=250", "lockstep_command_delay=0"});
  EXPECT_EQ(s.realtime_max_lag, 7u);
  EXPECT_EQ(s.startup_timeout_ns, 250 * kMs);
  EXPECT_EQ(s.lockstep_command_delay, 0u);
  settings.apply({"lockstep_command_delay=1"});
  EXPECT_EQ(s.lockstep_command_delay, 1u);
  try {
    settings.apply({"resend_ms=5"});
    FAIL() << "a key of only one bridge taken by the shared ones";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--set resend_ms: unknown test_bridge setting"), std::string::npos)
        << e.what();
  }
  try {
    settings.apply({"realtime_max_lag=0"});
    FAIL() << "0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--set realtime_max_lag=0"), std::string::npos) << e.what();
  }
  try {
    settings.apply({"lockstep_command_delay=2"});
    FAIL() << "a delay of 2 ticks accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--set lockstep_command_delay=2"), std::string::npos) << e.what();
  }
}

}  // namespace
