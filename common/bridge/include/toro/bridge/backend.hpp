#pragma once
// The one hardware interface of the bridge (the ros2_control idea): the bridge core (command intake and
// checks, the safe-mode latch, state publication, recording, timing, operator requests) runs the same
// for every robot; what differs is behind BridgeBackend. The Bullet plant (sim_bridge/backend) and the
// CANopen master (hw_bridge/backend) are its two implementations, so choosing the simulator or the CAN
// buses is choosing a back-end, not a second program.
//
// Real-time contract: every method marked "per tick" runs inside the 1 kHz cycle (or a lockstep tick)
// and must be noexcept, allocate nothing, block at most for a bounded time the method states, and
// never throw. Start-up methods (construction, start(), the column lists) may allocate and throw;
// between-tick methods (rearm(), push(), finish()) may print and allocate.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/bridge/readout.hpp"

namespace toro::bridge {

/// What the core asks a back-end to apply for one cycle. The spans are in robot joint order (the
/// back-end's joint count) and stay valid until the next cycle.
struct TickOutput {
  enum class Kind {
    kCommand,        ///< the sender's torques (`torque`), to be clamped to the effort limits
    kSenderDamping,  ///< damping -damping[i]*qd[i] with the sender's gains (COMMAND_DAMPING while armed)
    kSafeState,      ///< the back-end's safe output: no command yet, safe mode, stopping, or a damping
                     ///< request without gains. `damping` holds the newest gains (the sender's, or the
                     ///< bridge's default before any): the simulator damps with them, the CAN back-end
                     ///< uses the bus plan's safe state instead.
  };
  Kind kind = Kind::kSafeState;
  std::span<const double> torque, damping;
  std::uint32_t safe_reasons = 0;  ///< in force while this output is applied (SafeReason bits)
  bool stopping = false;           ///< the bridge is stopping: safe output before the back-end shuts down
};

/// What the core offers a back-end during a cycle. Implemented by the bridge node (and by the tests'
/// fakes). Every method is per tick: noexcept, no allocation.
class BridgeContext {
 public:
  virtual ~BridgeContext() = default;
  /// The tick of the cycle being run.
  virtual std::uint64_t tick() const noexcept = 0;
  virtual std::uint32_t safeReasons() const noexcept = 0;
  /// Enters (or stays in) safe mode with `reason` (SafeReason bits), as the supervisor's trip().
  virtual void trip(std::uint32_t reason) noexcept = 0;
  /// Monotonic time [ns] at which this cycle was scheduled to start (realtime; the wake-up in lockstep).
  virtual std::int64_t cycleStartNs() const noexcept = 0;
  /// Restarts the cycle clock from now: the next cycle starts one period after `now_ns` instead of
  /// counting the overrun (a cycle stretched on purpose, emulation only).
  virtual void restartCycleClock(std::int64_t now_ns) noexcept = 0;
  /// Publishes the back-end's readState() as the RobotState of `tick`. With `record_applied`
  /// non-empty, also records that state with those torques as the bridge.csv row of `tick`.
  virtual void publishState(std::uint64_t tick, std::span<const double> record_applied = {}) noexcept = 0;
  /// Records the bridge.csv row of the current tick: `state` at `time`, the torques `applied` during
  /// the cycle, and the back-end's extra columns (appendRecordingColumns()) in `extras`.
  virtual void recordState(double time, const SensorReadout& state, std::span<const double> applied,
                           std::span<const double> extras) noexcept = 0;
};

class BridgeBackend {
 public:
  virtual ~BridgeBackend() = default;

  // ---- start-up ----
  /// Joint count of the commands and states (robot order, kJointNames prefix).
  virtual std::size_t numJoints() const noexcept = 0;
  /// Control period [s].
  virtual double period() const noexcept = 0;
  /// True for a simulator: applyOutput() steps it, so the state after it is the next tick's and the core
  /// publishes it (and can hold a tick in lockstep). False for hardware: the back-end publishes the
  /// answer to its cycle itself through BridgeContext::publishState(), and runs realtime only.
  virtual bool stepped() const noexcept = 0;
  /// Realtime: whether missed cycles after an overrun are skipped (both back-ends: hardware, because a
  /// burst would delay every frame behind it; the simulator, because caught-up cycles come back to back,
  /// a fraction of a period apart, and the chain cannot answer them: a 2.6 ms stall of the simulator's own
  /// cycle tripped the 3-tick watchdog on three cycles in 0.6 ms, its stall charged to the controllers,
  /// test/bench/PROFILE.md) or caught up one after another (the test back-ends; the simulated time then
  /// keeps with the wall clock, a skipping simulator falls behind it by its stalls).
  virtual bool skipsMissedCycles() const noexcept = 0;
  /// Cycles of safe output on a stop request before the loop ends (0: end at once).
  virtual std::uint64_t stopCycles() const noexcept { return 0; }
  virtual bool hasGroundTruth() const noexcept { return false; }
  /// Extra columns of bridge.csv after the shared ones, and of bridge_timing.csv after its eight.
  virtual void appendRecordingColumns(std::vector<std::string>& /*columns*/) const {}
  virtual void appendTimingColumns(std::vector<std::string>& /*columns*/) const {}
  /// Called once the node's DDS endpoints exist, right before the first cycle (hardware: configure and
  /// start the devices, whose timeouts run from here).
  virtual void start() {}

  // ---- per tick (real-time: noexcept, no allocation, bounded) ----
  /// Start of every cycle, before the commands are taken (hardware: read the buses, supervise).
  virtual void beginCycle(BridgeContext& /*ctx*/) noexcept {}
  /// Applies `out` for one period (simulator: steps the plant; hardware: sends with SYNC and waits for
  /// the answer, bounded by its feedback deadline).
  virtual void applyOutput(const TickOutput& out, BridgeContext& ctx) noexcept = 0;
  /// The state to publish (robot order). `out` is sized by the core to numJoints().
  virtual void readState(SensorReadout& out) const noexcept = 0;
  /// The `time` of the RobotState of `tick` [s].
  virtual double stateTime(std::uint64_t tick) const noexcept = 0;
  /// False while the devices have not all come up (published as BRIDGE_STARTING).
  virtual bool ready() const noexcept { return true; }
  virtual void readGroundTruth(GroundTruthReadout& /*out*/) const noexcept {}
  /// The values of the extra timing columns of the cycle just run.
  virtual void writeTimingExtras(std::span<double> /*out*/) const noexcept {}
  /// Back-end part of the health text (e.g. the fault cause), NUL-terminated into `buf`. Called at the
  /// health rate, into preallocated storage.
  virtual void formatStatus(char* buf, std::size_t size) const noexcept {
    if (size > 0) buf[0] = '\0';
  }

  // ---- between ticks ----
  /// Operator re-arm: clears the back-end's own latched faults. False (and prints why) when the cause is
  /// still there; the core then stays in safe mode.
  virtual bool rearm() { return true; }
  /// Operator push: `force` (world, [N]) on link `body` for `duration_s`. False when not possible.
  virtual bool push(const std::string& /*body*/, const Vec3& /*force*/, double /*duration_s*/) {
    return false;
  }
  /// After the last cycle (hardware: disable the drives).
  virtual void finish() {}
};

}  // namespace toro::bridge
