#pragma once
// The CAN back-end of the bridge core: the CANopen master of the bus plan (CiA 402 drives, IMU, F/T)
// behind bridge::BridgeBackend. Realtime only (hardware cannot be stepped).
//
// Start-up: one bus endpoint per plan bus (waiting for the user-space hubs of the drive emulator up to
// connect_timeout_ms), then, once the node's DDS endpoints exist (start()), SDO configuration and NMT
// start of every drive and sensor. Each cycle: poll the master, send the output the core decided (or
// the plan's safe state) with SYNC, wait on the bus sockets until every drive and sensor has answered
// that SYNC, at most the plan's timing.feedback_wait_us (800; --set feedback_wait_us overrides) after
// the cycle start, and publish that answer as the RobotState of the tick (robot joint order, IMU, F/T
// -> contact wrenches). An answer incomplete at that deadline is published, as the state of its tick,
// at the start of the next cycle with the frames that came since (late_feedback=), as it is if still
// incomplete (the devices that did not answer keep their previous value; incomplete=). Nothing is
// published before every device has reported once.
//
// Every master fault (drive fault, EMCY, heartbeat loss, PDO timeout, bus-off, NMT state) trips
// SAFE_DRIVE_FAULT with the master's fault text in the health message. The safe output is the plan's
// safe state: joint damping -kd*dq within the torque limits (the master's own output while it is
// faulted). A re-arm re-arms the master first; the core's latch only when that succeeds. On stop:
// safe-state output for `stop_cycles`, then the drives are disabled and put to NMT pre-operational.
//
// Recording (<run_dir>/recording/hw_bridge.csv): every tick's output to the drives (see
// openRecording()); bridge.csv (the core's) holds the published states with the torque the drives were
// sent, bridge_timing.csv the core's columns + feedback_us, feedback_complete.
#include <poll.h>

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "toro/bridge/backend.hpp"
#include "toro/bridge/core.hpp"
#include "toro/core/node_options.hpp"
#include "toro/hw_bridge/bus_setup.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

namespace toro::hw_bridge {

struct HwSettings {
  bridge::CoreSettings core;                         // realtime_max_lag, startup_timeout_ms
  std::int64_t connect_timeout_ns = 30'000'000'000;  // waiting for the buses (emulator start-up)
  std::uint64_t stop_cycles = 50;                    // safe-state output before NMT stop on exit
  double contact_threshold_n = 20.0;                 // F/T normal force above which a contact is "in contact"
  std::int64_t feedback_wait_ns = -1;  // publish by this long after the cycle start; -1: the plan's
};

/// The hw_bridge --set settings of `o`. Throws std::invalid_argument naming the flag and the problem.
HwSettings hwSettingsFrom(const NodeOptions& o);

/// The bus plan of the run (--config, default the shipped one), checked for the bus load. Throws
/// std::invalid_argument naming the file and the problem (exit code 2).
canopen::BusPlan loadCheckedPlan(const NodeOptions& o);

class HwBackend final : public bridge::BridgeBackend {
 public:
  /// Opens the buses and maps the plan onto the robot. `run_dir` empty: no hw_bridge.csv. Start-up.
  HwBackend(canopen::BusPlan plan, const HwSettings& settings, const std::string& run_dir);

  std::size_t numJoints() const noexcept override { return kNumJoints; }
  double period() const noexcept override { return 1.0 / plan_.rateHz; }
  bool stepped() const noexcept override { return false; }
  bool skipsMissedCycles() const noexcept override { return true; }
  std::uint64_t stopCycles() const noexcept override { return settings_.stop_cycles; }
  void appendTimingColumns(std::vector<std::string>& columns) const override;
  /// SDO configuration and NMT start of every device (the PDO and heartbeat timeouts run from here).
  void start() override;

  void beginCycle(bridge::BridgeContext& ctx) noexcept override;
  void applyOutput(const bridge::TickOutput& out, bridge::BridgeContext& ctx) noexcept override;
  void readState(bridge::SensorReadout& out) const noexcept override;
  double stateTime(std::uint64_t tick) const noexcept override {
    return static_cast<double>(tick) / plan_.rateHz;
  }
  bool ready() const noexcept override { return master_->state() == canopen::MasterState::kRunning; }
  void writeTimingExtras(std::span<double> out) const noexcept override;
  void formatStatus(char* buf, std::size_t size) const noexcept override;
  bool rearm() override;
  void finish() override;

 private:
  void snapshotPdoCounts() noexcept;
  bool allAnswered() const noexcept;
  bool awaitFeedback(std::int64_t deadline_ns) noexcept;
  bool feedbackComplete() noexcept;
  void reportSilentDevices(std::uint64_t tick) noexcept;
  void superviseMaster(bridge::BridgeContext& ctx) noexcept;
  void describeMasterFault() noexcept;
  void sendCommand(const bridge::TickOutput& out) noexcept;
  void publish(bridge::BridgeContext& ctx, std::uint64_t tick) noexcept;
  void openRecording(const std::string& dir);
  void recordRow(std::uint64_t tick) noexcept;

  canopen::BusPlan plan_;
  HwSettings settings_;
  std::unique_ptr<canopen::CanopenMaster> master_;
  JointMap map_;
  std::vector<canopen::JointScaling> scaling_;  // plan order
  std::vector<double> limit_robot_, tau_plan_, tau_sent_robot_, row_, qd_used_;
  int imu_index_ = -1;
  std::array<int, kNumContacts> contact_sensor_{};
  std::unique_ptr<recording::CsvRecorder> recorder_;
  std::vector<std::uint64_t> tpdo_before_, pdo_before_;
  std::vector<pollfd> poll_fds_;
  std::chrono::steady_clock::time_point now_;  // the cycle's wake-up
  std::chrono::nanoseconds pdo_timeout_;
  std::int64_t feedback_wait_ns_ = 0, feedback_ns_ = 0;
  std::uint64_t late_feedback_ = 0, incomplete_feedback_ = 0, stretched_cycles_ = 0, nmt_resends_ = 0;
  std::uint32_t sent_reasons_ = 0;
  bool pending_publish_ = false, feedback_complete_ = false, answered_ = false, silent_reported_ = false;
  canopen::CommandStatus last_status_ = canopen::CommandStatus::kNotStarted;
  std::array<char, 160> fault_text_{};
  static constexpr std::uint64_t kSilentReportTicks = 2000;
};

}  // namespace toro::hw_bridge
