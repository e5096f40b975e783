#include "toro_can/error_frame.hpp"

#include <cstring>

#include "toro/core/enum_table.hpp"

namespace toro::can {

const char* toString(BusState s) noexcept {
  return core::enumEntry<BusState::kRestarted>(
      s, {"error-active", "error-warning", "error-passive", "bus-off", "restarted"}, "unknown");
}

ErrorDecodeStatus decodeErrorFrame(const canfd_frame& f, ErrorFrameInfo& out) noexcept {
  if ((f.can_id & CAN_ERR_FLAG) == 0) return ErrorDecodeStatus::kNotAnErrorFrame;
  if (f.len != CAN_ERR_DLC) return ErrorDecodeStatus::kBadLength;
  out = ErrorFrameInfo{};
  out.errorClass = f.can_id & CAN_ERR_MASK;
  out.lostArbitrationBit = f.data[0];
  out.controller = f.data[1];
  out.protocolType = f.data[2];
  out.protocolLocation = f.data[3];
  out.transceiver = f.data[4];
  out.txErrorCount = f.data[6];
  out.rxErrorCount = f.data[7];
  return ErrorDecodeStatus::kOk;
}

BusState nextBusState(BusState current, const ErrorFrameInfo& info) noexcept {
  if (info.errorClass & CAN_ERR_BUSOFF) return BusState::kBusOff;
  if (info.errorClass & CAN_ERR_RESTARTED) return BusState::kRestarted;
  bool passive = false, warning = false, active = false;
  if (info.errorClass & CAN_ERR_CRTL) {
    passive = (info.controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    warning = (info.controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    active = (info.controller & CAN_ERR_CRTL_ACTIVE) != 0;
  }
  if (info.hasCounters()) {
    const uint8_t worst = info.txErrorCount > info.rxErrorCount ? info.txErrorCount : info.rxErrorCount;
    if (worst >= CAN_ERROR_PASSIVE_THRESHOLD)
      passive = true;
    else if (worst >= CAN_ERROR_WARNING_THRESHOLD)
      warning = true;
    else if (!passive && !warning)
      active = true;
  }
  if (passive) return BusState::kErrorPassive;
  if (warning) return BusState::kErrorWarning;
  if (active) return BusState::kErrorActive;
  return current;
}

void makeErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC], canfd_frame& out) noexcept {
  std::memset(&out, 0, sizeof(out));
  out.can_id = CAN_ERR_FLAG | (error_class & CAN_ERR_MASK);
  out.len = CAN_ERR_DLC;
  std::memcpy(out.data, data, CAN_ERR_DLC);
}

void BusStateTracker::onErrorFrame(const ErrorFrameInfo& info) noexcept {
  ++error_frames_;
  const BusState next = nextBusState(state_, info);
  if (next == BusState::kBusOff && state_ != BusState::kBusOff) ++bus_off_count_;
  if (next == BusState::kRestarted && state_ != BusState::kRestarted) ++restart_count_;
  // A bus-off is only left through a restart; a stale warning frame must not hide it.
  if (state_ == BusState::kBusOff && next != BusState::kRestarted && next != BusState::kBusOff) return;
  state_ = next;
}

void BusStateTracker::acknowledgeRestart() noexcept {
  if (state_ == BusState::kRestarted) state_ = BusState::kErrorActive;
}

}  // namespace toro::can
