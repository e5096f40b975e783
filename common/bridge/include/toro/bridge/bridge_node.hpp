#pragma once
// The bridge process around a back-end: DDS (RobotState out, JointCommand and operator requests in,
// ground truth from a simulator), the recordings (bridge.csv, bridge_timing.csv), health, and the loop.
//
// Lockstep (stepped back-ends only): publishes RobotState(k), waits for JointCommand(k), applies it,
// steps, publishes RobotState(k+1). With lockstep_command_delay 1 (toro/bridge/core.hpp): publishes
// RobotState(k), steps with JointCommand(k-1), waits for JointCommand(k): one tick from state to torque as in
// realtime, and the step runs while the chain computes. While waiting it re-publishes the waiting state every
// resend period, so that stages that joined late (or were restarted) pick the tick up; stages answer a
// repeated tick with their last output. If no valid command arrives within the command timeout (start-up
// timeout for the first), the bridge enters safe mode and steps with the safe output. Realtime: a cycle every
// period on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME) applying the newest valid command; a simulator
// publishes RobotState(k) at the start of cycle k (computed by cycle k-1's step) and the command that answers
// it is applied from cycle k+1, as on a robot; an application watchdog on the command's header tick trips
// safe mode when it lags more than the allowed number of ticks, faster than the DDS deadline (kept as a
// backstop).
//
// Safe mode is sticky: only an OP_REARM operator request leaves it. Nothing malformed is ever applied.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "toro/bridge/backend.hpp"
#include "toro/bridge/core.hpp"
#include "toro/node/runtime.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace toro::bridge {

class BridgeNode final : private BridgeContext {
 public:
  /// Creates the DDS endpoints and the recordings (<run_dir>/recording), then starts the back-end.
  /// `runtime` is created by the caller before the back-end (its participant comes up first). Start-up.
  BridgeNode(const char* name, node::Runtime& runtime, const CoreSettings& settings, BridgeBackend& backend);
  ~BridgeNode() override;

  /// The loop, until --ticks or a stop request (then the back-end's stop cycles). Returns the exit code.
  int run();

  const BridgeCore& core() const noexcept { return core_; }

 private:
  // BridgeContext
  std::uint64_t tick() const noexcept override { return core_.tick(); }
  std::uint32_t safeReasons() const noexcept override { return core_.safety().reasons(); }
  void trip(std::uint32_t reason) noexcept override { core_.safety().trip(reason); }
  std::int64_t cycleStartNs() const noexcept override { return next_ns_; }
  void restartCycleClock(std::int64_t now_ns) noexcept override;
  void publishState(std::uint64_t tick, std::span<const double> record_applied = {}) noexcept override;
  void recordState(double time, const SensorReadout& state, std::span<const double> applied,
                   std::span<const double> extras) noexcept override;

  /// One pass of the loop: the stop, the commands, events and requests, the cycle when due, health.
  /// `wake_ns`: when this pass began (realtime: the cycle's wake-up). Real-time safe.
  void iterate(std::int64_t wake_ns) noexcept;
  bool drainCommands() noexcept;
  void handleEvents() noexcept;
  void onRequest(const msg::OperatorRequest& r);
  /// One control cycle (the back-end's step with the core's output), its timing row, the next tick; in
  /// lockstep the state publication around it (after the step; with a command delay, before). Real-time safe.
  void runCycle(std::int64_t wake_ns) noexcept;
  /// Lockstep: re-publishes the waiting state (and its truth) as sent, with fresh stamps. Real-time safe.
  void resendState() noexcept;
  /// Lockstep: whether to step now (publishes a resend). Realtime: the watchdog; always steps.
  bool decide(bool have_command, std::int64_t now) noexcept;
  void sleepUntilNextCycle(std::int64_t period_ns) noexcept;
  void openRecording(const std::string& dir);
  void recordRow(std::uint64_t tick, double time, const SensorReadout& state, std::span<const double> applied,
                 std::span<const double> extras) noexcept;
  void recordTiming(std::int64_t wake_late_ns, std::int64_t step_ns) noexcept;
  void publishHealth(bool final_report);

  const char* name_;
  node::Runtime& rt_;
  BridgeBackend& backend_;
  BridgeCore core_;
  std::unique_ptr<dds::Writer<msg::RobotState>> state_writer_;
  std::unique_ptr<dds::Reader<msg::JointCommand>> command_reader_;
  std::unique_ptr<dds::Writer<msg::GroundTruth>> truth_writer_;
  msg::RobotState state_;
  msg::JointCommand command_;
  msg::GroundTruth truth_msg_;
  SensorReadout readout_;
  GroundTruthReadout truth_;
  std::unique_ptr<recording::CsvRecorder> recorder_, timing_recorder_;
  std::vector<double> row_, timing_row_;
  std::string status_;
  std::int64_t start_ns_ = 0, next_ns_ = 0, period_ns_ = 0;
  std::uint64_t overruns_ = 0;
  // Loop state (iterate): a valid command since the last cycle; stopping; safe cycles left; done.
  bool have_command_ = false, stop_requested_ = false;
  std::atomic<bool> finished_{false};  // set in place (lockstep), read by the loop's thread
  std::uint64_t stopping_ = 0;
};

}  // namespace toro::bridge
