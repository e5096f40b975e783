#include "toro_can/can_bus.hpp"

#include <stdexcept>

#include "toro_can/socketcan_bus.hpp"
#include "toro_can/userspace_bus.hpp"

namespace toro::can {

bool CanBus::admitRx(RxFrame& rx, const std::vector<can_filter>& filters, can_err_mask_t err_mask) noexcept {
  if (rx.isError()) {
    // Like SocketCAN, error classes outside the mask are invisible, state tracking included.
    if (!acceptFrame(filters, err_mask, rx.frame.can_id)) {
      ++counters_.rxFiltered;
      return false;
    }
    ErrorFrameInfo info;
    if (decodeErrorFrame(rx.frame, info) == ErrorDecodeStatus::kOk)
      tracker_.onErrorFrame(info);
    else
      ++counters_.rxMalformed;
    ++counters_.rxErrorFrames;
    return true;
  }
  if (!acceptFrame(filters, err_mask, rx.frame.can_id)) {
    ++counters_.rxFiltered;
    return false;
  }
  ++counters_.rxFrames;
  return true;
}

CanStatus CanBus::admitTx(const canfd_frame& frame, FrameFormat fmt) noexcept {
  if (validateTxFrame(frame, fmt) != CanStatus::kOk) {
    ++counters_.txRejected;
    return CanStatus::kBadFrame;
  }
  if (tracker_.state() == BusState::kBusOff) {
    ++counters_.txRejected;
    return CanStatus::kBusOff;
  }
  return CanStatus::kOk;
}

std::size_t CanBus::sendBatch(const TxFrame* frames, std::size_t n, CanStatus* status) noexcept {
  std::size_t ok = 0;
  for (std::size_t i = 0; i < n; ++i) {
    status[i] = send(frames[i].frame, frames[i].format);
    ok += status[i] == CanStatus::kOk;
  }
  return ok;
}

const char* toString(BusConfig::Kind k) noexcept {
  return k == BusConfig::Kind::kSocketCan ? "socketcan" : "userspace";
}

std::unique_ptr<CanBus> makeBus(const BusConfig& cfg) {
  if (cfg.name.empty()) throw std::runtime_error("CAN bus config: empty bus name");
  if (cfg.nominalBitrate == 0 || cfg.dataBitrate == 0)
    throw std::runtime_error("CAN bus '" + cfg.name + "': bitrates must be > 0");
  if (cfg.kind == BusConfig::Kind::kSocketCan) return std::make_unique<SocketCanBus>(cfg);
  return std::make_unique<UserSpaceBus>(cfg);
}

}  // namespace toro::can
