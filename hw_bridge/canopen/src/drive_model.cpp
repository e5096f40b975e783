#include "toro_canopen/drive_model.hpp"

#include <cstring>

#include "toro_canopen/pdo.hpp"

namespace toro::canopen {

namespace {
constexpr uint32_t kCobInvalid = 0x80000000u;
constexpr uint16_t kEmcyHeartbeat = 0x8130;  // CiA 301: life guard / heartbeat error
constexpr uint16_t kEmcyPdoLength = 0x8210;  // PDO not processed due to length error
}  // namespace

Cia402Drive::Cia402Drive(const DriveModelConfig& cfg) : cfg_(cfg) {
  const uint8_t n = cfg.nodeId;
  add(0x1000, 0, 4, kConst, false, cfg.deviceType);
  add(0x1001, 0, 1, kRo, false, 0);
  add(0x1008, 0, 0, kConst, false, 0);  // visible string, served by segmented upload
  add(0x1016, 0, 1, kConst, false, 1);
  add(0x1016, 1, 4, kRw, false, 0);
  add(0x1017, 0, 2, kRw, false, 0);
  add(0x1018, 0, 1, kConst, false, 2);
  add(0x1018, 1, 4, kConst, false, cfg.vendorId);
  add(0x1018, 2, 4, kConst, false, cfg.productCode);
  add(0x1400, 0, 1, kConst, false, 2);
  add(0x1400, 1, 4, kRw, false, rpdoCobId(1, n));
  add(0x1400, 2, 1, kRw, false, 0xFF);
  add(0x1600, 0, 1, kRw, false, 0);
  for (uint8_t s = 1; s <= 8; ++s) add(0x1600, s, 4, kRw, false, 0);
  add(0x1800, 0, 1, kConst, false, 2);
  add(0x1800, 1, 4, kRw, false, tpdoCobId(1, n) | kCobInvalid);
  add(0x1800, 2, 1, kRw, false, 0xFF);
  add(0x1A00, 0, 1, kRw, false, 0);
  for (uint8_t s = 1; s <= 8; ++s) add(0x1A00, s, 4, kRw, false, 0);
  add(0x603F, 0, 2, kRo, true, 0);
  add(0x6040, 0, 2, kRw, true, 0);
  add(0x6041, 0, 2, kRo, true, 0);
  add(0x605A, 0, 2, kRw, false, 2, true);  // quick stop option code: 2 = stop, then switch on disabled
  add(0x6060, 0, 1, kRw, true, 0, true);
  add(0x6061, 0, 1, kRo, true, 0, true);
  add(0x6064, 0, 4, kRo, true, 0, true);
  add(0x606C, 0, 4, kRo, true, 0, true);
  add(0x6071, 0, 2, kRw, true, 0, true);
  add(0x6072, 0, 2, kRw, true, 1000);
  add(0x6076, 0, 4, kRw, false, cfg.ratedTorqueMilliNm);
  add(0x6077, 0, 2, kRo, true, 0, true);
  add(0x6502, 0, 4, kConst, false, 1u << 9);  // supported drive modes: cyclic synchronous torque only
}

void Cia402Drive::add(uint16_t idx, uint8_t sub, uint8_t size, Access a, bool mappable, uint32_t v,
                      bool is_signed) {
  if (od_count_ < kMaxEntries) od_[od_count_++] = Entry{idx, sub, size, a, mappable, is_signed, v};
}

Cia402Drive::Entry* Cia402Drive::find(uint16_t idx, uint8_t sub) noexcept {
  for (std::size_t i = 0; i < od_count_; ++i)
    if (od_[i].index == idx && od_[i].sub == sub) return &od_[i];
  return nullptr;
}
const Cia402Drive::Entry* Cia402Drive::find(uint16_t idx, uint8_t sub) const noexcept {
  for (std::size_t i = 0; i < od_count_; ++i)
    if (od_[i].index == idx && od_[i].sub == sub) return &od_[i];
  return nullptr;
}
uint32_t Cia402Drive::value(uint16_t idx, uint8_t sub) const noexcept {
  const Entry* e = find(idx, sub);
  return e ? e->value : 0;
}
void Cia402Drive::setValue(uint16_t idx, uint8_t sub, uint32_t v) noexcept {
  if (Entry* e = find(idx, sub)) e->value = v;
}

bool Cia402Drive::readObject(uint16_t index, uint8_t sub, uint32_t& v) const noexcept {
  const Entry* e = find(index, sub);
  if (!e) return false;
  v = index == 0x6041 ? statusword() : e->value;
  return true;
}

uint16_t Cia402Drive::statusword() const noexcept {
  uint16_t s = encodeStatusword(power_) | sw::kRemote;
  if (power_ == PowerState::kOperationEnabled) s |= sw::kTargetReached;
  return s;
}

int16_t Cia402Drive::appliedTorquePermille() const noexcept {
  if (power_ != PowerState::kOperationEnabled) return 0;
  const int32_t t = static_cast<int16_t>(value(0x6071, 0));
  const int32_t maxT = static_cast<int32_t>(value(0x6072, 0) & 0xFFFF);
  return static_cast<int16_t>(t > maxT ? maxT : (t < -maxT ? -maxT : t));
}

void Cia402Drive::setFeedback(int32_t pos, int32_t vel, int16_t torque) noexcept {
  setValue(0x6064, 0, static_cast<uint32_t>(pos));
  setValue(0x606C, 0, static_cast<uint32_t>(vel));
  setValue(0x6077, 0, static_cast<uint16_t>(torque));
}

void Cia402Drive::enterFault(uint16_t code) noexcept {
  error_code_ = code;
  emcy_code_ = code;
  emcy_pending_ = true;
  setValue(0x603F, 0, code);
  setValue(0x1001, 0, 0x01);                                                    // generic error
  if (power_ != PowerState::kFault) power_ = PowerState::kFaultReactionActive;  // 13
}

void Cia402Drive::injectFault(uint16_t error_code) noexcept {
  enterFault(error_code);
}

void Cia402Drive::resetCommunication() noexcept {
  setValue(0x1400, 1, rpdoCobId(1, cfg_.nodeId));
  setValue(0x1400, 2, 0xFF);
  setValue(0x1800, 1, tpdoCobId(1, cfg_.nodeId) | kCobInvalid);
  setValue(0x1800, 2, 0xFF);
  setValue(0x1600, 0, 0);
  setValue(0x1A00, 0, 0);
  setValue(0x1017, 0, 0);
  setValue(0x1016, 1, 0);
  consumer_armed_ = false;
  seg_active_ = false;
  rpdo_pending_ = false;
  sync_count_ = 0;
}

void Cia402Drive::resetApplication() noexcept {
  setValue(0x6060, 0, 0);
  setValue(0x6061, 0, 0);
  setValue(0x6040, 0, 0);
  setValue(0x6071, 0, 0);
  setValue(0x6072, 0, 1000);
  setValue(0x605A, 0, 2);
  prev_controlword_ = 0;
  error_code_ = 0;
  setValue(0x603F, 0, 0);
  setValue(0x1001, 0, 0);
  power_ = PowerState::kNotReadyToSwitchOn;
}

std::size_t Cia402Drive::powerOn(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept {
  resetApplication();
  resetCommunication();
  power_ = PowerState::kSwitchOnDisabled;  // 0, 1: self-test done
  nmt_ = NmtState::kPreOperational;
  last_heartbeat_sent_ = now;
  if (muted_ || cap == 0) return 0;
  encodeHeartbeat(cfg_.nodeId, NmtState::kBootUp, out[0].frame);
  out[0].format = FrameFormat::kClassic;
  return 1;
}

uint32_t Cia402Drive::checkMappingWrite(uint16_t idx, uint8_t sub, uint32_t v) const noexcept {
  const bool rx = idx == 0x1600;
  const uint32_t cob = value(rx ? 0x1400 : 0x1800, 1);
  // CiA 301 §7.5.2.36: mapping may only change while the PDO is invalid.
  if (!(cob & kCobInvalid)) return static_cast<uint32_t>(SdoAbortCode::kDeviceState);
  if (sub == 0) {
    if (v > 8) return static_cast<uint32_t>(SdoAbortCode::kValueTooHigh);
    uint32_t bits = 0;
    for (uint8_t s = 1; s <= v; ++s) {
      const uint32_t m = value(idx, s);
      const Entry* e = find(static_cast<uint16_t>(m >> 16), static_cast<uint8_t>(m >> 8));
      if (!e || !e->mappable || (m & 0xFF) != e->size * 8u)
        return static_cast<uint32_t>(SdoAbortCode::kNotMappable);
      bits += m & 0xFF;
    }
    const uint32_t maxBytes = cfg_.canFd ? 64 : 8;
    if (bits > maxBytes * 8) return static_cast<uint32_t>(SdoAbortCode::kPdoLengthExceeded);
    return 0;
  }
  if (value(idx, 0) != 0) return static_cast<uint32_t>(SdoAbortCode::kDeviceState);  // sub0 must be 0 first
  const Entry* e = find(static_cast<uint16_t>(v >> 16), static_cast<uint8_t>(v >> 8));
  if (!e) return static_cast<uint32_t>(SdoAbortCode::kNoObject);
  if (!e->mappable || (v & 0xFF) != e->size * 8u) return static_cast<uint32_t>(SdoAbortCode::kNotMappable);
  if (rx && e->access != kRw) return static_cast<uint32_t>(SdoAbortCode::kNotMappable);
  return 0;
}

uint32_t Cia402Drive::writeObject(uint16_t idx, uint8_t sub, uint32_t v, uint8_t size) noexcept {
  Entry* e = find(idx, sub);
  if (!e) {
    for (std::size_t i = 0; i < od_count_; ++i)
      if (od_[i].index == idx) return static_cast<uint32_t>(SdoAbortCode::kNoSubIndex);
    return static_cast<uint32_t>(SdoAbortCode::kNoObject);
  }
  if (e->access != kRw) return static_cast<uint32_t>(SdoAbortCode::kReadOnly);
  if (size != 0 && size != e->size)
    return static_cast<uint32_t>(size > e->size ? SdoAbortCode::kLengthTooHigh : SdoAbortCode::kLengthTooLow);
  if (e->size < 4) v &= (1u << (8 * e->size)) - 1u;
  switch (idx) {
    case 0x6060:
      if (v != 10) return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);  // only CST supported
      setValue(0x6061, 0, v);
      break;
    case 0x6072:
      if (v > 32767) return static_cast<uint32_t>(SdoAbortCode::kValueTooHigh);
      break;
    case 0x605A:
      if (v != 1 && v != 2 && v != 5 && v != 6) return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);
      break;
    case 0x1600:
    case 0x1A00:
      if (const uint32_t a = checkMappingWrite(idx, sub, v)) return a;
      break;
    case 0x1400:
    case 0x1800:
      if (sub == 1) {
        if ((v & 0x1FFFF800u) != 0 || (v & 0x7FF) == 0)
          return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);
        // Changing the id of a valid PDO is not allowed (CiA 301): invalidate first.
        if (!(e->value & kCobInvalid) && !(v & kCobInvalid) && (v & 0x7FF) != (e->value & 0x7FF))
          return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);
      } else if (sub == 2 && v > 240 && v < 254) {
        return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);
      }
      break;
    case 0x1016:
      if (((v >> 16) & 0xFF) > 127) return static_cast<uint32_t>(SdoAbortCode::kInvalidValue);
      consumer_armed_ = false;
      break;
    default:
      break;
  }
  e->value = v;
  return 0;
}

std::size_t Cia402Drive::handleSdo(const canfd_frame& f, OutFrame* out, std::size_t cap) noexcept {
  if (cap == 0) return 0;
  const uint8_t n = cfg_.nodeId;
  out[0].format = FrameFormat::kClassic;
  canfd_frame& r = out[0].frame;
  const SdoMessage m = decodeSdo(f, false);
  auto abort = [&](uint16_t idx, uint8_t sub, uint32_t code) {
    seg_active_ = false;
    encodeSdoAbort(n, idx, sub, code, true, r);
    return std::size_t{1};
  };
  switch (m.kind) {
    case SdoMessage::Kind::kDownloadInitiate: {
      if (!m.expedited)
        return abort(m.index, m.subIndex, static_cast<uint32_t>(SdoAbortCode::kInvalidCommand));
      const uint32_t code =
          writeObject(m.index, m.subIndex, m.value(), m.sizeIndicated ? static_cast<uint8_t>(m.size) : 0);
      if (code) return abort(m.index, m.subIndex, code);
      encodeSdoDownloadAck(n, m.index, m.subIndex, r);
      return 1;
    }
    case SdoMessage::Kind::kUploadInitiate: {
      const Entry* e = find(m.index, m.subIndex);
      if (!e) {
        for (std::size_t i = 0; i < od_count_; ++i)
          if (od_[i].index == m.index)
            return abort(m.index, m.subIndex, static_cast<uint32_t>(SdoAbortCode::kNoSubIndex));
        return abort(m.index, m.subIndex, static_cast<uint32_t>(SdoAbortCode::kNoObject));
      }
      if (m.index == 0x1008) {
        seg_active_ = true;
        seg_toggle_ = false;
        seg_offset_ = 0;
        encodeSdoUploadSegmentedInit(n, m.index, m.subIndex, static_cast<uint32_t>(cfg_.deviceName.size()),
                                     r);
        return 1;
      }
      uint32_t v = 0;
      readObject(m.index, m.subIndex, v);
      encodeSdoUploadExpedited(n, m.index, m.subIndex, v, e->size, r);
      return 1;
    }
    case SdoMessage::Kind::kUploadSegmentRequest: {
      if (!seg_active_) return abort(0, 0, static_cast<uint32_t>(SdoAbortCode::kInvalidCommand));
      if (m.toggle != seg_toggle_) return abort(0x1008, 0, static_cast<uint32_t>(SdoAbortCode::kToggleBit));
      const std::size_t left = cfg_.deviceName.size() - seg_offset_;
      const uint8_t k = static_cast<uint8_t>(left > 7 ? 7 : left);
      const bool last = left <= 7;
      encodeSdoUploadSegment(
          n, seg_toggle_, reinterpret_cast<const uint8_t*>(cfg_.deviceName.data()) + seg_offset_, k, last, r);
      seg_offset_ += k;
      seg_toggle_ = !seg_toggle_;
      if (last) seg_active_ = false;
      return 1;
    }
    case SdoMessage::Kind::kAbort:
      seg_active_ = false;
      return 0;
    case SdoMessage::Kind::kDownloadSegment:
    case SdoMessage::Kind::kInvalid:
    default:
      return abort(m.index, m.subIndex, static_cast<uint32_t>(SdoAbortCode::kInvalidCommand));
  }
}

void Cia402Drive::applyControlword(uint16_t c) noexcept {
  setValue(0x6040, 0, c);
  const int16_t qsOption = static_cast<int16_t>(value(0x605A, 0));
  const PowerState next = nextPowerState(power_, c, prev_controlword_, qsOption >= 5);
  if (power_ == PowerState::kFault && next == PowerState::kSwitchOnDisabled) {
    error_code_ = 0;  // 15: fault reset clears the error and reports it with EMCY 0x0000
    setValue(0x603F, 0, 0);
    setValue(0x1001, 0, 0);
    emcy_code_ = 0;
    emcy_pending_ = true;
  }
  power_ = next;
  prev_controlword_ = c;
}

void Cia402Drive::receiveRpdo(const canfd_frame& f) noexcept {
  uint32_t bits = 0;
  const uint32_t count = value(0x1600, 0);
  for (uint8_t s = 1; s <= count; ++s) bits += value(0x1600, s) & 0xFF;
  if (count == 0 || f.len * 8u < bits) {
    emcy_code_ = kEmcyPdoLength;
    emcy_pending_ = true;
    return;
  }
  pending_rpdo_ = f;
  rpdo_pending_ = true;
}

void Cia402Drive::commitRpdo() noexcept {
  // Generic decoding through the mapping in 0x1600; the controlword goes through the state machine.
  rpdo_pending_ = false;
  const uint32_t count = value(0x1600, 0);
  std::size_t off = 0;
  bool haveCw = false;
  uint16_t cwNew = 0;
  for (uint8_t s = 1; s <= count; ++s) {
    const uint32_t m = value(0x1600, s);
    const uint16_t idx = static_cast<uint16_t>(m >> 16);
    const std::size_t bytes = (m & 0xFF) / 8;
    uint32_t v = 0;
    for (std::size_t i = 0; i < bytes && off + i < sizeof(pending_rpdo_.data); ++i)
      v |= static_cast<uint32_t>(pending_rpdo_.data[off + i]) << (8 * i);
    off += bytes;
    if (idx == 0x6040) {
      cwNew = static_cast<uint16_t>(v);
      haveCw = true;
    } else {
      setValue(idx, static_cast<uint8_t>(m >> 8), v);
    }
  }
  if (haveCw) applyControlword(cwNew);
}

std::size_t Cia402Drive::emitPending(OutFrame* out, std::size_t cap) noexcept {
  if (!emcy_pending_ || cap == 0 || muted_) return 0;
  emcy_pending_ = false;
  Emergency e;
  e.node = cfg_.nodeId;
  e.errorCode = emcy_code_;
  e.errorRegister = static_cast<uint8_t>(value(0x1001, 0));
  encodeEmergency(e, out[0].frame);
  out[0].format = FrameFormat::kClassic;
  return 1;
}

std::size_t Cia402Drive::handleSync(Clock::time_point, OutFrame* out, std::size_t cap) noexcept {
  ++sync_count_;
  if (power_ == PowerState::kFaultReactionActive) power_ = PowerState::kFault;  // 14
  if (power_ == PowerState::kQuickStopActive && static_cast<int16_t>(value(0x605A, 0)) < 5)
    power_ = PowerState::kSwitchOnDisabled;  // quick stop finished (option codes 1, 2)
  const uint32_t rxType = value(0x1400, 2);
  if (rpdo_pending_ && rxType <= 240) commitRpdo();
  std::size_t n = emitPending(out, cap);
  const uint32_t cob = value(0x1800, 1);
  const uint32_t txType = value(0x1800, 2);
  if (nmt_ != NmtState::kOperational || (cob & kCobInvalid) || txType == 0 || txType > 240 || muted_)
    return n;
  if (sync_count_ % txType != 0 || n >= cap) return n;
  OutFrame& o = out[n];
  std::memset(&o.frame, 0, sizeof(o.frame));
  o.frame.can_id = cob & 0x7FF;
  const uint32_t count = value(0x1A00, 0);
  std::size_t off = 0;
  for (uint8_t s = 1; s <= count; ++s) {
    const uint32_t m = value(0x1A00, s);
    uint32_t v = 0;
    readObject(static_cast<uint16_t>(m >> 16), static_cast<uint8_t>(m >> 8), v);
    const std::size_t bytes = (m & 0xFF) / 8;
    for (std::size_t i = 0; i < bytes; ++i) o.frame.data[off + i] = static_cast<uint8_t>(v >> (8 * i));
    off += bytes;
  }
  if (off > 8) {
    o.format = FrameFormat::kFd;
    o.frame.flags = CANFD_FDF | CANFD_BRS;
    o.frame.len = static_cast<uint8_t>(toro::can::fdPaddedLength(off));
  } else {
    o.format = FrameFormat::kClassic;
    o.frame.len = static_cast<uint8_t>(off);
  }
  return n + 1;
}

std::size_t Cia402Drive::onFrame(const canfd_frame& f, FrameFormat fmt, Clock::time_point now, OutFrame* out,
                                 std::size_t cap) noexcept {
  (void)fmt;
  if (f.can_id & (CAN_ERR_FLAG | CAN_EFF_FLAG | CAN_RTR_FLAG)) return 0;
  const canid_t id = f.can_id & CAN_SFF_MASK;
  std::size_t n = emitPending(out, cap);
  if (id == kNmtCobId) {
    NmtCommand cmd;
    uint8_t node;
    if (!decodeNmt(f, cmd, node) || (node != 0 && node != cfg_.nodeId)) return n;
    switch (cmd) {
      case NmtCommand::kStart:
        nmt_ = NmtState::kOperational;
        break;
      case NmtCommand::kStop:
        nmt_ = NmtState::kStopped;
        break;
      case NmtCommand::kEnterPreOperational:
        nmt_ = NmtState::kPreOperational;
        break;
      case NmtCommand::kResetNode:
        return n + powerOn(now, out + n, cap - n);
      case NmtCommand::kResetCommunication: {
        resetCommunication();
        nmt_ = NmtState::kPreOperational;
        if (!muted_ && n < cap) {
          encodeHeartbeat(cfg_.nodeId, NmtState::kBootUp, out[n].frame);
          out[n].format = FrameFormat::kClassic;
          ++n;
        }
        break;
      }
    }
    return n;
  }
  if (id == kSyncCobId && f.len <= 1) return n + handleSync(now, out + n, cap - n);
  if (id == sdoRxCobId(cfg_.nodeId)) {
    if (nmt_ == NmtState::kStopped || nmt_ == NmtState::kBootUp || muted_) return n;
    return n + handleSdo(f, out + n, cap - n);
  }
  const uint32_t rxCob = value(0x1400, 1);
  if (!(rxCob & kCobInvalid) && id == (rxCob & 0x7FF)) {
    if (nmt_ != NmtState::kOperational) return n;
    receiveRpdo(f);
    if (value(0x1400, 2) >= 254 && rpdo_pending_) commitRpdo();  // event-driven: act at once
    return n;
  }
  const uint32_t consumer = value(0x1016, 1);
  if (consumer != 0 && id == heartbeatCobId(static_cast<uint8_t>((consumer >> 16) & 0x7F))) {
    uint8_t node;
    NmtState st;
    if (decodeHeartbeat(f, node, st)) {
      consumer_armed_ = true;  // CiA 301: monitoring starts with the first heartbeat received
      last_master_heartbeat_ = now;
    }
  }
  return n;
}

std::size_t Cia402Drive::tick(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept {
  std::size_t n = 0;
  if (power_ == PowerState::kFaultReactionActive) power_ = PowerState::kFault;  // 14: reaction done
  const uint32_t consumer = value(0x1016, 1);
  const uint32_t consumerMs = consumer & 0xFFFF;
  if (consumer_armed_ && consumerMs != 0 &&
      now - last_master_heartbeat_ > std::chrono::milliseconds(consumerMs)) {
    consumer_armed_ = false;
    const bool powered = power_ == PowerState::kSwitchedOn || power_ == PowerState::kOperationEnabled ||
                         power_ == PowerState::kQuickStopActive;
    if (powered) {
      enterFault(kEmcyHeartbeat);  // 0x6007 abort connection option 1: fault
    } else {
      emcy_code_ = kEmcyHeartbeat;
      emcy_pending_ = true;
    }
  }
  n += emitPending(out + n, cap - n);
  const uint32_t hbMs = value(0x1017, 0);
  if (hbMs != 0 && now - last_heartbeat_sent_ >= std::chrono::milliseconds(hbMs)) {
    last_heartbeat_sent_ = now;
    if (!muted_ && n < cap) {
      encodeHeartbeat(cfg_.nodeId, nmt_, out[n].frame);
      out[n].format = FrameFormat::kClassic;
      ++n;
    }
  }
  return n;
}

}  // namespace toro::canopen
