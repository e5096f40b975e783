#pragma once
// The bridge's decisions, the same for every back-end and free of DDS, so that they are tested with a
// fake back-end: which commands are taken (nothing malformed ever reaches an actuator), the sticky
// safe-mode latch (only an operator re-arm leaves it), the lockstep wait (resend, command timeout), the
// realtime watchdog on the command's header tick, and what output the back-end applies each cycle.
// The bridge node (bridge_node.hpp) does the DDS side and the loop around it.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/bridge/backend.hpp"
#include "toro/bridge/safety.hpp"
#include "toro/core/node_options.hpp"

namespace toro::bridge {

struct CoreSettings {
  bool lockstep = true;
  std::int64_t resend_ns = 100'000'000;              // lockstep: re-publish the waiting tick
  std::int64_t command_timeout_ns = 500'000'000;     // lockstep: no command for the tick -> safe mode
  std::int64_t startup_timeout_ns = 15'000'000'000;  // no first command -> safe mode
  std::uint64_t realtime_max_lag = 3;                // realtime watchdog on the command's tick [ticks]
  // Lockstep: ticks from a state to the step its command is applied in. 0: the command of tick k drives the
  // step k -> k+1 (the chain runs while the plant waits: a tick costs the step plus the chain). 1: the step
  // k -> k+1 applies the command of tick k-1 (the first command drives the first two steps), as realtime
  // and a robot do (the state is read at the cycle's start, its command applied from the next cycle); the
  // plant steps while the chain computes, so a tick costs the longer of the two. Bit-reproducible either way.
  std::uint64_t lockstep_command_delay = kDefaultLockstepCommandDelay;
  double default_damping = 0.0;  // damping gains before a sender gave its own [N m s/rad]
  double max_damping = 200.0;    // largest damping gain accepted from a sender
};

/// Registers the --set keys every bridge has (realtime_max_lag, startup_timeout_ms, lockstep_command_delay)
/// on `settings`; applying them writes into `s`, which must outlive settings.apply(). Start-up only.
void addCoreSettings(Settings& settings, CoreSettings& s);

/// A JointCommand as the core reads it (views into the received sample, no copy).
struct CommandView {
  std::span<const double> torque, damping;
  std::uint64_t tick = 0;
  bool damping_mode = false;         // COMMAND_DAMPING
  std::int64_t bridge_stamp_ns = 0;  // of the RobotState the command answers (latency diagnostics)
  std::int64_t arrival_ns = 0;       // CLOCK_MONOTONIC when the transport delivered it; 0 = unknown
};

enum class Intake { kApplied, kLate, kMalformed };
enum class LockstepAction { kWait, kResend, kAdvance };

class BridgeCore {
 public:
  /// `name` prefixes the messages on stderr. Start-up (allocates the command buffers).
  BridgeCore(const char* name, const CoreSettings& settings, BridgeBackend& backend);

  /// Takes one received command at the current tick. A malformed one (wrong size, NaN/Inf, damping out of
  /// range, future tick) trips kSafeMalformedCommand and none of it is kept; a late one (lockstep: for a
  /// tick already passed; realtime: older than realtime_max_lag) is counted and ignored. Real-time safe.
  Intake offer(const CommandView& c, std::int64_t now_ns) noexcept;
  /// The DDS deadline on JointCommand was missed (counts only once a command was received).
  void deadlineMissed() noexcept;

  /// Lockstep: (re)starts the wait for the command of the current tick (after publishing its state).
  void startWaiting(std::int64_t now_ns) noexcept { waiting_since_ns_ = last_send_ns_ = now_ns; }
  /// Lockstep: Advance once the command the tick applies is in (`have_command`: one was taken since the
  /// last cycle; with a command delay, ticks up to the delay are covered by the first command), or after the
  /// command timeout (start-up timeout before the first command), which trips safe mode; Resend (re-publish
  /// the waiting state) every resend period while waiting; else Wait. Real-time safe.
  LockstepAction lockstepStep(bool have_command, std::int64_t now_ns) noexcept;
  /// Realtime: trips kSafeCommandTimeout when the newest command's tick lags the bridge tick by more than
  /// realtime_max_lag, kSafeStartup when no command came within the start-up timeout. Real-time safe.
  void realtimeWatchdog(std::int64_t since_start_ns) noexcept;

  /// What the back-end is to apply this cycle. Real-time safe.
  TickOutput output(bool stopping) const noexcept;
  /// Runs one cycle of the back-end with output(stopping). Real-time safe.
  void cycle(bool stopping, BridgeContext& ctx) noexcept { backend_.applyOutput(output(stopping), ctx); }
  /// After a cycle (and its timing row): the next tick; the command taken is no longer fresh.
  void advance() noexcept {
    ++tick_;
    fresh_ = false;
  }

  /// Operator requests (between ticks; print on stderr).
  void requestSafeMode();
  /// Re-arms the back-end first (its latched faults) and the latch only when that succeeds.
  bool requestRearm();

  SafetySupervisor& safety() noexcept { return safety_; }
  const SafetySupervisor& safety() const noexcept { return safety_; }
  std::uint64_t tick() const noexcept { return tick_; }
  bool everCommanded() const noexcept { return ever_commanded_; }
  std::uint64_t lastCommandTick() const noexcept { return last_command_tick_; }
  bool freshCommand() const noexcept { return fresh_; }
  /// State -> torque latency of the newest applied command: its RobotState's publication to the bridge
  /// taking it (lockstep: on arrival; realtime: at the start of the cycle that applies it, so ~1 period
  /// by construction).
  std::int64_t commandLatencyNs() const noexcept { return latency_ns_; }
  /// Its RobotState's publication to the command's arrival (the transport's delivery): the chain's own
  /// latency in realtime too; -1 when the arrival time is unknown.
  std::int64_t commandArrivalNs() const noexcept { return arrival_latency_ns_; }
  std::uint64_t malformedCommands() const noexcept { return malformed_; }
  std::uint64_t lateCommands() const noexcept { return late_; }
  std::uint64_t watchdogTrips() const noexcept { return watchdog_trips_; }
  const CoreSettings& settings() const noexcept { return settings_; }
  const char* name() const noexcept { return name_; }

  /// "<SAFE|running> <back-end text> reasons=.. malformed=.. late=.. watchdog=.. overruns=.. rearms=.."
  /// into `buf` (no allocation; at the health rate).
  void formatStatus(char* buf, std::size_t size, std::uint64_t overruns) const noexcept;

 private:
  const char* name_;
  CoreSettings settings_;
  BridgeBackend& backend_;
  CommandLimits limits_;
  SafetySupervisor safety_;
  std::vector<double> torque_, damping_;
  bool damping_mode_ = false, has_sender_damping_ = false, ever_commanded_ = false, fresh_ = false;
  std::uint64_t tick_ = 0, last_command_tick_ = 0;
  std::int64_t latency_ns_ = 0, arrival_latency_ns_ = -1, waiting_since_ns_ = 0, last_send_ns_ = 0;
  std::uint64_t malformed_ = 0, late_ = 0, watchdog_trips_ = 0;
};

/// Realtime: when the cycle after one that started at `previous_start_ns` starts [ns, CLOCK_MONOTONIC],
/// `now_ns` being the time the loop is ready for it. Normally a period later (at once if that is gone:
/// up to a period late, the cycle runs late). After an overrun (that start more than a period gone) with
/// `skip_missed` (BridgeBackend::skipsMissedCycles) the start moves on by whole periods to the last one
/// gone and `*skipped` is set: one late cycle at once, then the grid again. So an overrun is followed by
/// at most two close cycles (the late one and the next on the grid), never by the whole backlog back to
/// back (caught up, every missed cycle comes at once, faster than any chain can answer). Real-time safe:
/// arithmetic only.
std::int64_t nextCycleStart(std::int64_t previous_start_ns, std::int64_t now_ns, std::int64_t period_ns,
                            bool skip_missed, bool* skipped) noexcept;

}  // namespace toro::bridge
