#include "toro_canopen/sensor_device.hpp"

namespace toro::canopen {

std::size_t CanSensorDevice::powerOn(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept {
  nmt_ = NmtState::kPreOperational;
  heartbeat_ms_ = 0;
  last_heartbeat_ = now;
  if (muted_ || cap == 0) return 0;
  encodeHeartbeat(cfg_.nodeId, NmtState::kBootUp, out[0].frame);
  out[0].format = FrameFormat::kClassic;
  return 1;
}

std::size_t CanSensorDevice::onFrame(const canfd_frame& f, FrameFormat, Clock::time_point now, OutFrame* out,
                                     std::size_t cap) noexcept {
  if (cap == 0 || (f.can_id & (CAN_ERR_FLAG | CAN_EFF_FLAG | CAN_RTR_FLAG))) return 0;
  const canid_t id = f.can_id & CAN_SFF_MASK;
  const uint8_t n = cfg_.nodeId;
  if (id == kNmtCobId) {
    NmtCommand cmd;
    uint8_t node;
    if (!decodeNmt(f, cmd, node) || (node != 0 && node != n)) return 0;
    switch (cmd) {
      case NmtCommand::kStart:
        nmt_ = NmtState::kOperational;
        return 0;
      case NmtCommand::kStop:
        nmt_ = NmtState::kStopped;
        return 0;
      case NmtCommand::kEnterPreOperational:
        nmt_ = NmtState::kPreOperational;
        return 0;
      case NmtCommand::kResetNode:
      case NmtCommand::kResetCommunication:
        return powerOn(now, out, cap);
    }
    return 0;
  }
  if (muted_) return 0;
  if (id == kSyncCobId && nmt_ == NmtState::kOperational) {
    if (cfg_.type == SensorType::kImu) {
      imu_.sequence = sequence_++;
      encodeImu(n, imu_, out[0].frame);
    } else {
      encodeFt(n, ft_, out[0].frame);
    }
    out[0].format = FrameFormat::kFd;
    return 1;
  }
  if (id != sdoRxCobId(n) || nmt_ == NmtState::kStopped) return 0;
  const SdoMessage m = decodeSdo(f, false);
  out[0].format = FrameFormat::kClassic;
  auto abort = [&](uint32_t code) {
    encodeSdoAbort(n, m.index, m.subIndex, code, true, out[0].frame);
    return std::size_t{1};
  };
  if (m.kind == SdoMessage::Kind::kUploadInitiate) {
    if (m.index == 0x1000 && m.subIndex == 0)
      encodeSdoUploadExpedited(n, 0x1000, 0, cfg_.deviceType, 4, out[0].frame);
    else if (m.index == 0x1017 && m.subIndex == 0)
      encodeSdoUploadExpedited(n, 0x1017, 0, heartbeat_ms_, 2, out[0].frame);
    else if (m.index == 0x1018 && m.subIndex == 1)
      encodeSdoUploadExpedited(n, 0x1018, 1, cfg_.vendorId, 4, out[0].frame);
    else
      return abort(static_cast<uint32_t>(SdoAbortCode::kNoObject));
    return 1;
  }
  if (m.kind == SdoMessage::Kind::kDownloadInitiate && m.expedited) {
    if (m.index == 0x1017 && m.subIndex == 0) {
      if (m.sizeIndicated && m.size != 2) return abort(static_cast<uint32_t>(SdoAbortCode::kLengthMismatch));
      heartbeat_ms_ = static_cast<uint16_t>(m.value());
      last_heartbeat_ = now;
      encodeSdoDownloadAck(n, m.index, m.subIndex, out[0].frame);
      return 1;
    }
    if (m.index == 0x1000 || m.index == 0x1018) return abort(static_cast<uint32_t>(SdoAbortCode::kReadOnly));
    return abort(static_cast<uint32_t>(SdoAbortCode::kNoObject));
  }
  if (m.kind == SdoMessage::Kind::kAbort) return 0;
  return abort(static_cast<uint32_t>(SdoAbortCode::kInvalidCommand));
}

std::size_t CanSensorDevice::tick(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept {
  if (heartbeat_ms_ == 0 || now - last_heartbeat_ < std::chrono::milliseconds(heartbeat_ms_)) return 0;
  last_heartbeat_ = now;
  if (muted_ || cap == 0) return 0;
  encodeHeartbeat(cfg_.nodeId, nmt_, out[0].frame);
  out[0].format = FrameFormat::kClassic;
  return 1;
}

}  // namespace toro::canopen
