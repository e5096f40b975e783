#pragma once
// CANopen master for CiA 402 torque-controlled drives over one or more buses.
//
// Start-up (may allocate, block and throw, naming the node and object):
//   CanopenMaster m(plan, buses);   // buses[i] is the endpoint of plan.buses[i]
//   m.configure();                  // NMT pre-op, SDO: 0x1000 check, 0x6060 = 10, PDO mapping,
//                                   // 0x6072, heartbeat producer 0x1017 / consumer 0x1016; every
//                                   // transfer retried sdo_retries times after sdo_timeout_ms
//   m.start(now);                   // NMT start; state Enabling
// Per tick (1 kHz), allocation-free, exception-free, bounded, non-blocking:
//   m.poll(now);                    // drain TPDOs / heartbeats / EMCY / error frames, check timeouts
//   m.feedback()                    // joint positions [rad], velocities [rad/s], torques [N·m]
//   m.command(tau, now);            // clamp + encode RPDOs for every drive, then SYNC on every bus
//   m.commandSafeState(now);        // or: the plan's safe-state output, without latching a fault
// A fault (drive fault/EMCY, heartbeat loss, PDO timeout, bus-off, drive leaving NMT operational,
// enable timeout) latches state Fault: the master outputs the safe state (damping torque or quick
// stop, from the plan) until rearm() succeeds.
//
// Joint index space: plan.jointNames() order (bus by bus, drive by drive).
//
// NMT start handshake: after start() / rearm() a device has `heartbeat_timeout_ms` to report
// operational (heartbeat 05 or, for a drive, a TPDO). A pre-operational heartbeat inside that window
// is one it produced before it saw the NMT start (e.g. still queued in the master's receive queue
// after the SDO configuration) and is not a fault. A device still pre-operational after the window
// gets the NMT start again (node-addressed, at most kNmtStartResends times, nmtStartResends()), then
// latches kFaultNmtState. Boot-up or stopped heartbeats, and pre-operational ones after the device
// reported operational, latch kFaultNmtState at once.
//
// Destruction while started (Enabling, Running, Fault) runs shutdown(): the drives never keep the
// last torque when the master's process leaves without a clean stop (exception, early return).

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "toro_can/can_bus.hpp"
#include "toro_canopen/bus_config.hpp"
#include "toro_canopen/cia301.hpp"
#include "toro_canopen/cia402.hpp"
#include "toro_canopen/pdo.hpp"
#include "toro_canopen/sensors.hpp"

namespace toro::canopen {

enum class MasterState : uint8_t { kUnconfigured, kConfigured, kEnabling, kRunning, kFault };
const char* toString(MasterState s) noexcept;

/// Fault reasons (bit set).
enum FaultReason : uint32_t {
  kFaultNone = 0,
  kFaultDrive = 1u << 0,      ///< statusword Fault / FaultReactionActive
  kFaultEmergency = 1u << 1,  ///< EMCY with a non-zero error code
  kFaultHeartbeatLoss = 1u << 2,
  kFaultPdoTimeout = 1u << 3,
  kFaultBusOff = 1u << 4,
  kFaultNmtState = 1u << 5,  ///< heartbeat says not operational (or boot-up: drive reset)
  kFaultEnableTimeout = 1u << 6,
  kFaultSendFailed = 1u << 7,  ///< bus refused RPDO / SYNC
};
/// "drive fault|heartbeat loss" style text into buf (no allocation). Returns buf.
const char* describeFaults(uint32_t reasons, char* buf, std::size_t size) noexcept;

enum class CommandStatus : uint8_t {
  kOk,                 ///< torques sent
  kEnabling,           ///< power state machine in progress: zero torque sent
  kSafeState,          ///< faulted: safe-state output sent
  kRejectedNonFinite,  ///< NaN/Inf in the command: nothing of it encoded, safe-state output sent
  kRejectedSize,       ///< wrong vector length: safe-state output sent
  kNotStarted,
};
const char* toString(CommandStatus s) noexcept;

struct DriveStatus {
  uint16_t statusword = 0;
  PowerState power = PowerState::kUnknown;
  NmtState nmt = NmtState::kBootUp;
  bool heartbeatSeen = false;
  bool operationalSeen = false;  ///< reported operational since the last NMT start
  std::chrono::steady_clock::time_point lastHeartbeat{};
  std::chrono::steady_clock::time_point lastTpdo{};
  uint64_t tpdoCount = 0;
  uint16_t lastEmergencyCode = 0;
  uint32_t faults = 0;  ///< latched reasons for this drive
  uint16_t lastControlword = 0;
  uint64_t badFrames = 0;  ///< TPDO / EMCY / heartbeat frames of this node that failed to decode
  int16_t lastTargetPermille = 0;
};

struct SensorStatus {
  NmtState nmt = NmtState::kBootUp;
  bool heartbeatSeen = false;
  bool operationalSeen = false;  ///< reported operational since the last NMT start
  std::chrono::steady_clock::time_point lastPdo{};
  std::chrono::steady_clock::time_point lastHeartbeat{};
  uint64_t pdoCount = 0;
  uint64_t badFrames = 0;
  uint32_t faults = 0;
};

/// Joint-space feedback, preallocated to jointCount() at construction.
struct JointFeedback {
  std::vector<double> position;  ///< rad
  std::vector<double> velocity;  ///< rad/s
  std::vector<double> torque;    ///< N·m (measured)
  std::vector<uint8_t> fresh;    ///< 1 when a TPDO arrived in the last poll()
};

struct FaultRecord {
  uint32_t reasons = 0;
  int bus = -1;
  int joint = -1;  ///< joint index, -1 for bus-level faults
  int sensor = -1;
  std::chrono::steady_clock::time_point when{};
};

class CanopenMaster {
 public:
  using Clock = std::chrono::steady_clock;

  /// Refuses a plan above its bus-load limit (checkBusLoad, throws BusConfigError), validates the
  /// plan against the buses (same count) and preallocates everything.
  CanopenMaster(const BusPlan& plan, std::vector<std::unique_ptr<toro::can::CanBus>> buses);
  /// shutdown() when started (Enabling, Running or Fault).
  ~CanopenMaster();
  CanopenMaster(const CanopenMaster&) = delete;
  CanopenMaster& operator=(const CanopenMaster&) = delete;

  /// NMT start re-sent to a device that is still pre-operational this often before it is a fault.
  static constexpr int kNmtStartResends = 2;

  /// Start-up SDO configuration of every drive and sensor (blocking, bounded: at most
  /// (sdo_retries + 1) x sdo_timeout_ms per transfer). Throws std::runtime_error naming the bus, node,
  /// joint and object on failure (abort code decoded). Every retry is reported on stderr with the bus,
  /// device, node and object.
  void configure();
  /// NMT start all nodes, begin enabling. Real-time safe but meant for start-up.
  void start(Clock::time_point now) noexcept;

  /// Per-tick receive and supervision. Real-time: no allocation, no exceptions, no blocking; at most
  /// 8 x (devices + 4) frames per bus are read per call.
  void poll(Clock::time_point now) noexcept;
  /// Per-tick transmit: one RPDO per drive, then SYNC per bus (and the master heartbeat when due).
  /// `tauNm` has jointCount() entries in plan order. Each entry is clamped to +-torque_limit_nm.
  /// Non-finite entries reject the whole vector before anything is encoded. Real-time: no
  /// allocation, no exceptions, no blocking.
  CommandStatus command(std::span<const double> tau_nm, Clock::time_point now) noexcept;
  /// Per-tick transmit of the plan's safe-state output without a fault (the caller's own safe mode,
  /// e.g. a command watchdog): `damping` sends -kd*dq within the limits to the enabled drives (zero
  /// torque when the velocity is older than pdo_timeout_ms); `quick_stop` sends zero torque (a quick
  /// stop would take the drives out of Operation enabled, which only a fault does). While enabling,
  /// the enable sequence goes on with zero torque; while faulted it is the fault's safe state.
  /// Nothing is latched: a later command() sends torques again. Returns SafeState, Enabling or
  /// NotStarted. Real-time: no allocation, no exceptions, no blocking.
  CommandStatus commandSafeState(Clock::time_point now) noexcept;
  /// Explicit re-arm after a fault. Succeeds (true) only when no bus is off and every device's
  /// heartbeat is fresh. Then faults clear, NMT start is re-sent, faulted drives get a fault reset
  /// and the enable sequence runs again with a fresh PDO grace period (a PDO loss that persists
  /// faults again after pdo_timeout_ms). Real-time safe.
  bool rearm(Clock::time_point now) noexcept;
  /// Disable voltage to every drive (committed by a SYNC), then NMT pre-operational to all nodes:
  /// the drives apply no torque and stop their PDOs; state Configured (start() again to resume).
  /// Real-time safe. Also run by the destructor when started.
  void shutdown() noexcept;

  MasterState state() const noexcept { return state_; }
  uint32_t activeFaults() const noexcept { return faults_; }
  const FaultRecord& firstFault() const noexcept { return first_fault_; }
  const JointFeedback& feedback() const noexcept { return feedback_; }
  const DriveStatus& drive(std::size_t joint) const noexcept { return drives_[joint].status; }
  std::size_t jointCount() const noexcept { return drives_.size(); }
  const std::vector<std::string>& jointNames() const noexcept { return joint_names_; }
  std::chrono::nanoseconds heartbeatAge(std::size_t joint, Clock::time_point now) const noexcept;
  std::chrono::nanoseconds pdoAge(std::size_t joint, Clock::time_point now) const noexcept;
  /// Sensors in plan order (bus by bus).
  std::size_t sensorCount() const noexcept { return sensors_.size(); }
  const std::string& sensorName(std::size_t i) const noexcept { return sensors_[i].cfg.name; }
  SensorType sensorType(std::size_t i) const noexcept { return sensors_[i].cfg.type; }
  const ImuSample& imu(std::size_t i) const noexcept { return sensors_[i].imu; }
  const FtSample& ft(std::size_t i) const noexcept { return sensors_[i].ft; }
  const SensorStatus& sensorStatus(std::size_t i) const noexcept { return sensors_[i].status; }
  toro::can::CanBus& bus(std::size_t i) noexcept { return *buses_[i].bus; }
  std::size_t busCount() const noexcept { return buses_.size(); }
  uint64_t rejectedCommands() const noexcept { return rejected_commands_; }
  uint64_t clampedCommands() const noexcept { return clamped_commands_; }
  /// Pre-operational heartbeats after NMT start that were taken as produced before it (no fault).
  uint64_t staleHeartbeats() const noexcept { return stale_heartbeats_; }
  /// Node-addressed NMT starts re-sent to devices that stayed pre-operational.
  uint64_t nmtStartResends() const noexcept { return nmt_start_resends_; }
  const BusPlan& plan() const noexcept { return plan_; }

 private:
  // NMT start handshake of one device (see the header comment).
  struct StartHandshake {
    Clock::time_point since{};  // last NMT start sent to the device
    int resends = 0;
  };
  struct Drive {
    DriveConfig cfg;
    std::size_t bus;
    DriveStatus status;
    StartHandshake start{};
  };
  struct Sensor {
    SensorConfig cfg;
    std::size_t bus;
    SensorStatus status;
    ImuSample imu;
    FtSample ft;
    StartHandshake start{};
  };
  struct Bus {
    std::unique_ptr<toro::can::CanBus> bus;
    std::vector<int16_t> routeDrive;   // COB-ID (11 bit) -> joint index, -1 none
    std::vector<int16_t> routeSensor;  // COB-ID -> sensor index
    uint32_t faults = 0;
    std::size_t rxBudget = 0;
    // The cycle's frames of this bus (RPDOs in drive order, SYNC, heartbeat), sent with one
    // CanBus::sendBatch; sized at construction (drives + 2), so sendAll() never allocates.
    std::vector<toro::can::TxFrame> tx;
    std::vector<int> txJoint;  // joint of each frame in tx, -1 = SYNC, -2 = heartbeat (no fault on failure)
    std::vector<toro::can::CanStatus> txStatus;
    std::size_t txCount = 0;
  };
  void latch(uint32_t reasons, int bus, int joint, int sensor, Clock::time_point now) noexcept;
  void handleFrame(std::size_t bus, const toro::can::RxFrame& rx, Clock::time_point now) noexcept;
  void supervise(Clock::time_point now) noexcept;
  void sendAll(Clock::time_point now, bool use_tau, std::span<const double> tau) noexcept;
  void configureBus(std::size_t b);
  void beginStartHandshake(Clock::time_point now) noexcept;
  // A non-operational heartbeat of a device: true when it is a fault (see the header comment).
  bool nmtStateIsFault(NmtState s, bool operational_seen, const StartHandshake& h,
                       Clock::time_point now) noexcept;
  // Still pre-operational after the window: re-send NMT start (bounded); true when it is a fault.
  bool superviseStart(std::size_t bus, uint8_t node, NmtState nmt, bool operational_seen, bool heartbeat_seen,
                      StartHandshake& h, Clock::time_point now) noexcept;

  BusPlan plan_;
  std::vector<Bus> buses_;
  std::vector<Drive> drives_;
  std::vector<Sensor> sensors_;
  std::vector<std::string> joint_names_;
  JointFeedback feedback_;
  MasterState state_ = MasterState::kUnconfigured;
  uint32_t faults_ = 0;
  FaultRecord first_fault_;
  Clock::time_point enable_start_{};
  Clock::time_point last_master_heartbeat_{};
  uint64_t rejected_commands_ = 0;
  uint64_t clamped_commands_ = 0;
  uint64_t stale_heartbeats_ = 0;
  uint64_t nmt_start_resends_ = 0;
  std::chrono::nanoseconds hb_timeout_, pdo_timeout_, enable_timeout_;
};

}  // namespace toro::canopen
