#pragma once
// Device side of a torque-controlled CiA 402 drive, for the drive emulator: a subset of the object
// dictionary, SDO server (expedited download/upload, segmented upload), NMT slave, PDO handling on
// SYNC with the mapping the master programs, heartbeat producer and consumer, EMCY, fault injection.
//
// Usage by an emulator (one Cia402Drive per simulated joint, all on one bus endpoint):
//   for each received frame:   n = drive.onFrame(frame, fmt, now, out, cap); send out[0..n)
//   every emulator step:       n = drive.tick(now, out, cap); send out[0..n)
//                              drive.setFeedback(pos, vel, torque) from the physics
//                              tau = drive.appliedTorquePermille() -> physics
// Real-time promise: onFrame()/tick()/setFeedback() never allocate or throw; the object dictionary is
// a fixed array built in the constructor.

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include "toro_canopen/cia301.hpp"
#include "toro_canopen/cia402.hpp"

namespace toro::canopen {

/// A frame a device model answers with (sent as it is: CanBus::sendBatch takes an array of them).
using OutFrame = toro::can::TxFrame;

struct DriveModelConfig {
  uint8_t nodeId = 1;
  bool canFd = true;                 ///< PDOs longer than 8 bytes need CAN FD
  uint32_t deviceType = 0x00020192;  ///< 0x1000: CiA 402, servo drive
  uint32_t vendorId = 0x00000000;
  uint32_t productCode = 0x544F524F;                      ///< "TORO"
  std::string deviceName = "toro-emulated-cia402-drive";  ///< 0x1008 (segmented upload)
  uint32_t ratedTorqueMilliNm = 1000;                     ///< 0x6076
};

class Cia402Drive {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Cia402Drive(const DriveModelConfig& cfg);

  /// Power-on / reset: NMT initialisation -> pre-operational, boot-up message, power state
  /// NotReadyToSwitchOn -> SwitchOnDisabled (transitions 0, 1). Returns frames written to out.
  std::size_t powerOn(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept;
  /// Process one frame from the bus (NMT, SYNC, SDO request, RPDO, heartbeats of the master).
  std::size_t onFrame(const canfd_frame& f, FrameFormat fmt, Clock::time_point now, OutFrame* out,
                      std::size_t cap) noexcept;
  /// Time-driven behaviour: heartbeat production, heartbeat-consumer timeout, fault reaction end.
  std::size_t tick(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept;

  // ---- physics side ----
  void setFeedback(int32_t position_counts, int32_t velocity_counts_per_s, int16_t torque_permille) noexcept;
  /// Target torque the power stage applies now (per mille): 0 unless OperationEnabled, clamped to
  /// the max torque 0x6072.
  int16_t appliedTorquePermille() const noexcept;

  // ---- fault injection ----
  /// Internal fault with a CiA 402 / CiA 301 error code (e.g. 0x2310 over-current): transition 13 to
  /// FaultReactionActive, EMCY on the next onFrame()/tick(), then Fault (14) on the next tick/SYNC.
  void injectFault(uint16_t error_code) noexcept;
  /// Muted drives send nothing (cable cut / dead node) but keep processing.
  void setMuted(bool muted) noexcept { muted_ = muted; }

  // ---- inspection ----
  PowerState powerState() const noexcept { return power_; }
  NmtState nmtState() const noexcept { return nmt_; }
  uint16_t statusword() const noexcept;
  uint8_t nodeId() const noexcept { return cfg_.nodeId; }
  int8_t modeOfOperation() const noexcept { return static_cast<int8_t>(value(0x6060, 0)); }
  uint16_t lastEmergencyCode() const noexcept { return error_code_; }
  /// Object dictionary read (tests / emulator). False when the object does not exist.
  bool readObject(uint16_t index, uint8_t sub, uint32_t& value) const noexcept;
  /// Local write through the same checks as an SDO download; returns the abort code (0 = ok).
  uint32_t writeObject(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) noexcept;

 private:
  enum Access : uint8_t { kRo, kRw, kConst };
  struct Entry {
    uint16_t index;
    uint8_t sub;
    uint8_t size;  // bytes
    Access access;
    bool mappable;
    bool isSigned;
    uint32_t value;
  };
  static constexpr std::size_t kMaxEntries = 64;

  void add(uint16_t idx, uint8_t sub, uint8_t size, Access a, bool mappable, uint32_t v,
           bool is_signed = false);
  Entry* find(uint16_t idx, uint8_t sub) noexcept;
  const Entry* find(uint16_t idx, uint8_t sub) const noexcept;
  uint32_t value(uint16_t idx, uint8_t sub) const noexcept;
  void setValue(uint16_t idx, uint8_t sub, uint32_t v) noexcept;
  void resetCommunication() noexcept;
  void resetApplication() noexcept;
  std::size_t handleSdo(const canfd_frame& f, OutFrame* out, std::size_t cap) noexcept;
  std::size_t handleSync(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept;
  void receiveRpdo(const canfd_frame& f) noexcept;
  void commitRpdo() noexcept;
  void applyControlword(uint16_t c) noexcept;
  std::size_t emitPending(OutFrame* out, std::size_t cap) noexcept;
  uint32_t checkMappingWrite(uint16_t idx, uint8_t sub, uint32_t v) const noexcept;
  void enterFault(uint16_t code) noexcept;

  DriveModelConfig cfg_;
  std::array<Entry, kMaxEntries> od_{};
  std::size_t od_count_ = 0;
  NmtState nmt_ = NmtState::kBootUp;
  PowerState power_ = PowerState::kNotReadyToSwitchOn;
  uint16_t prev_controlword_ = 0;
  bool rpdo_pending_ = false;
  canfd_frame pending_rpdo_{};  // synchronous RPDO: buffered until the next SYNC (CiA 301)
  uint32_t sync_count_ = 0;
  bool muted_ = false;
  bool emcy_pending_ = false;
  uint16_t error_code_ = 0;
  uint16_t emcy_code_ = 0;
  Clock::time_point last_heartbeat_sent_{};
  bool consumer_armed_ = false;
  Clock::time_point last_master_heartbeat_{};
  // segmented upload state
  bool seg_active_ = false;
  bool seg_toggle_ = false;
  std::size_t seg_offset_ = 0;
};

}  // namespace toro::canopen
