#pragma once
// Decoding of SocketCAN error frames (<linux/can/error.h>) and controller state tracking.
// Pure functions, no allocation, no exceptions (real-time safe).

#include <cstdint>

#include "toro_can/frame.hpp"

namespace toro::can {

/// Fault-confinement state of the CAN controller (ISO 11898-1), plus `Restarted`: the controller came
/// back from bus-off (CAN_ERR_RESTARTED); it behaves as error-active but tells the application that a
/// bus-off happened since the last acknowledge.
enum class BusState : uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff, kRestarted };
const char* toString(BusState s) noexcept;

/// Decoded content of one error frame. Fields are meaningful when the matching class bit is set.
struct ErrorFrameInfo {
  uint32_t errorClass = 0;         ///< can_id & CAN_ERR_MASK (CAN_ERR_TX_TIMEOUT, ... CAN_ERR_CNT)
  uint8_t lostArbitrationBit = 0;  ///< data[0]
  uint8_t controller = 0;          ///< data[1], CAN_ERR_CRTL_*
  uint8_t protocolType = 0;        ///< data[2], CAN_ERR_PROT_*
  uint8_t protocolLocation = 0;    ///< data[3], CAN_ERR_PROT_LOC_*
  uint8_t transceiver = 0;         ///< data[4], CAN_ERR_TRX_*
  uint8_t txErrorCount = 0;        ///< data[6] (valid when errorClass has CAN_ERR_CNT)
  uint8_t rxErrorCount = 0;        ///< data[7] (valid when errorClass has CAN_ERR_CNT)
  bool hasCounters() const noexcept { return (errorClass & CAN_ERR_CNT) != 0; }
};

enum class ErrorDecodeStatus : uint8_t { kOk, kNotAnErrorFrame, kBadLength };

/// Decode an error frame. Requires CAN_ERR_FLAG in can_id and len == CAN_ERR_DLC (8).
ErrorDecodeStatus decodeErrorFrame(const canfd_frame& f, ErrorFrameInfo& out) noexcept;

/// State implied by one decoded error frame, or `current` when the frame says nothing about the
/// fault-confinement state. Priority: bus-off > restarted > passive > warning > active; error counters
/// (CAN_ERR_CNT) are mapped with the ISO thresholds 96 (warning) / 128 (passive).
BusState nextBusState(BusState current, const ErrorFrameInfo& info) noexcept;

/// Build an error frame (used by the user-space bus and by tests).
void makeErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC], canfd_frame& out) noexcept;

/// Tracks the controller state across error frames.
class BusStateTracker {
 public:
  /// Feed one received error frame. Real-time safe.
  void onErrorFrame(const ErrorFrameInfo& info) noexcept;
  BusState state() const noexcept { return state_; }
  uint32_t busOffCount() const noexcept { return bus_off_count_; }
  uint32_t restartCount() const noexcept { return restart_count_; }
  uint32_t errorFrameCount() const noexcept { return error_frames_; }
  /// Turn `Restarted` into `ErrorActive` once the application handled the bus-off.
  void acknowledgeRestart() noexcept;

 private:
  BusState state_ = BusState::kErrorActive;
  uint32_t bus_off_count_ = 0;
  uint32_t restart_count_ = 0;
  uint32_t error_frames_ = 0;
};

}  // namespace toro::can
