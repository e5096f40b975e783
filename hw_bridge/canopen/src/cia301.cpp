#include "toro_canopen/cia301.hpp"

#include <cstring>

namespace toro::canopen {

namespace {
void classic(canid_t id, uint8_t len, canfd_frame& out) {
  std::memset(&out, 0, sizeof(out));
  out.can_id = id;
  out.len = len;
}

// What an SDO frame carries besides its command byte.
enum class SdoLayout : uint8_t {
  kNone,     ///< nothing (an unknown command specifier: Kind::kInvalid)
  kMux,      ///< index, sub-index
  kMuxSize,  ///< index, sub-index, expedited data or the segmented transfer's size
  kToggle,   ///< toggle bit
  kSegment,  ///< toggle bit, up to 7 data bytes, last-segment bit
  kAbort,    ///< index, sub-index, abort code
};
struct SdoSpec {
  SdoMessage::Kind kind = SdoMessage::Kind::kInvalid;
  SdoLayout layout = SdoLayout::kNone;
};
// By command specifier (CiA 301 §7.2.4.3: the top three bits of byte 0), client -> server (ccs) and
// server -> client (scs); 4 is an abort either way, 5..7 mean nothing.
using Kind = SdoMessage::Kind;
constexpr SdoSpec kSdoSpecs[2][8] = {
    {{Kind::kDownloadSegment, SdoLayout::kSegment},
     {Kind::kDownloadInitiate, SdoLayout::kMuxSize},
     {Kind::kUploadInitiate, SdoLayout::kMux},
     {Kind::kUploadSegmentRequest, SdoLayout::kToggle},
     {Kind::kAbort, SdoLayout::kAbort}},
    {{Kind::kUploadSegment, SdoLayout::kSegment},
     {Kind::kDownloadSegmentAck, SdoLayout::kToggle},
     {Kind::kUploadInitiateResponse, SdoLayout::kMuxSize},
     {Kind::kDownloadInitiateAck, SdoLayout::kMux},
     {Kind::kAbort, SdoLayout::kAbort}},
};
}  // namespace

const char* toString(NmtState s) noexcept {
  switch (s) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "unknown";
}

void encodeNmt(NmtCommand cmd, uint8_t node, canfd_frame& out) noexcept {
  classic(kNmtCobId, 2, out);
  out.data[0] = static_cast<uint8_t>(cmd);
  out.data[1] = node;
}

bool decodeNmt(const canfd_frame& f, NmtCommand& cmd, uint8_t& node) noexcept {
  if (!isStdDataFrame(f) || f.can_id != kNmtCobId || f.len != 2) return false;
  switch (f.data[0]) {
    case 0x01:
    case 0x02:
    case 0x80:
    case 0x81:
    case 0x82:
      break;
    default:
      return false;
  }
  if (f.data[1] > 127) return false;
  cmd = static_cast<NmtCommand>(f.data[0]);
  node = f.data[1];
  return true;
}

void encodeSync(canfd_frame& out) noexcept {
  classic(kSyncCobId, 0, out);
}

void encodeHeartbeat(uint8_t node, NmtState state, canfd_frame& out) noexcept {
  classic(heartbeatCobId(node), 1, out);
  out.data[0] = static_cast<uint8_t>(state);
}

bool decodeHeartbeat(const canfd_frame& f, uint8_t& node, NmtState& state) noexcept {
  if (!isStdDataFrame(f) || f.len != 1) return false;
  const canid_t id = f.can_id & CAN_SFF_MASK;
  if (id < 0x701 || id > 0x77F) return false;
  const uint8_t s = f.data[0] & 0x7F;  // bit 7 is the (node-guarding) toggle bit
  switch (s) {
    case 0x00:
    case 0x04:
    case 0x05:
    case 0x7F:
      break;
    default:
      return false;
  }
  node = static_cast<uint8_t>(id - 0x700);
  state = static_cast<NmtState>(s);
  return true;
}

void encodeEmergency(const Emergency& e, canfd_frame& out) noexcept {
  classic(emcyCobId(e.node), 8, out);
  putU16(out.data, e.errorCode);
  out.data[2] = e.errorRegister;
  std::memcpy(out.data + 3, e.vendor, 5);
}

bool decodeEmergency(const canfd_frame& f, Emergency& out) noexcept {
  if (!isStdDataFrame(f) || f.len != 8) return false;
  const canid_t id = f.can_id & CAN_SFF_MASK;
  if (id < 0x081 || id > 0x0FF) return false;
  out.node = static_cast<uint8_t>(id - 0x080);
  out.errorCode = getU16(f.data);
  out.errorRegister = f.data[2];
  std::memcpy(out.vendor, f.data + 3, 5);
  return true;
}

const char* sdoAbortDescription(uint32_t code) noexcept {
  switch (static_cast<SdoAbortCode>(code)) {
    case SdoAbortCode::kToggleBit:
      return "toggle bit not alternated";
    case SdoAbortCode::kTimeout:
      return "SDO protocol timed out";
    case SdoAbortCode::kInvalidCommand:
      return "client/server command specifier not valid or unknown";
    case SdoAbortCode::kOutOfMemory:
      return "out of memory";
    case SdoAbortCode::kUnsupportedAccess:
      return "unsupported access to an object";
    case SdoAbortCode::kWriteOnly:
      return "attempt to read a write only object";
    case SdoAbortCode::kReadOnly:
      return "attempt to write a read only object";
    case SdoAbortCode::kNoObject:
      return "object does not exist in the object dictionary";
    case SdoAbortCode::kNotMappable:
      return "object cannot be mapped to the PDO";
    case SdoAbortCode::kPdoLengthExceeded:
      return "number and length of objects to be mapped would exceed PDO length";
    case SdoAbortCode::kParameterIncompatible:
      return "general parameter incompatibility";
    case SdoAbortCode::kHardwareError:
      return "access failed due to a hardware error";
    case SdoAbortCode::kLengthMismatch:
      return "data type does not match, length of service parameter does not match";
    case SdoAbortCode::kLengthTooHigh:
      return "data type does not match, length of service parameter too high";
    case SdoAbortCode::kLengthTooLow:
      return "data type does not match, length of service parameter too low";
    case SdoAbortCode::kNoSubIndex:
      return "sub-index does not exist";
    case SdoAbortCode::kInvalidValue:
      return "invalid value for parameter";
    case SdoAbortCode::kValueTooHigh:
      return "value of parameter written too high";
    case SdoAbortCode::kValueTooLow:
      return "value of parameter written too low";
    case SdoAbortCode::kGeneralError:
      return "general error";
    case SdoAbortCode::kDataTransfer:
      return "data cannot be transferred or stored to the application";
    case SdoAbortCode::kLocalControl:
      return "data cannot be transferred because of local control";
    case SdoAbortCode::kDeviceState:
      return "data cannot be transferred because of the present device state";
  }
  return "unknown SDO abort code";
}

uint32_t SdoMessage::value() const noexcept {
  uint32_t v = 0;
  const uint32_t n = size > 4 ? 4 : size;
  for (uint32_t i = 0; i < n; ++i) v |= static_cast<uint32_t>(data[i]) << (8 * i);
  return v;
}

SdoMessage decodeSdo(const canfd_frame& f, bool from_server) noexcept {
  SdoMessage m;
  if (!isStdDataFrame(f) || f.len != 8) return m;
  const uint8_t c = f.data[0];
  const SdoSpec spec = kSdoSpecs[from_server ? 1 : 0][c >> 5];
  m.kind = spec.kind;
  if (spec.layout == SdoLayout::kMux || spec.layout == SdoLayout::kMuxSize ||
      spec.layout == SdoLayout::kAbort) {
    m.index = getU16(f.data + 1);
    m.subIndex = f.data[3];
  }
  switch (spec.layout) {
    case SdoLayout::kNone:
    case SdoLayout::kMux:
      break;
    case SdoLayout::kMuxSize:
      m.expedited = (c & 0x02) != 0;
      m.sizeIndicated = (c & 0x01) != 0;
      if (m.expedited) {
        m.size = m.sizeIndicated ? 4u - ((c >> 2) & 0x03) : 4u;
        std::memcpy(m.data, f.data + 4, 4);
      } else {
        m.size = m.sizeIndicated ? getU32(f.data + 4) : 0;
      }
      break;
    case SdoLayout::kToggle:
      m.toggle = (c & 0x10) != 0;
      break;
    case SdoLayout::kSegment:
      m.toggle = (c & 0x10) != 0;
      m.segmentLength = static_cast<uint8_t>(7 - ((c >> 1) & 0x07));
      m.last = (c & 0x01) != 0;
      std::memcpy(m.data, f.data + 1, 7);
      break;
    case SdoLayout::kAbort:
      m.abortCode = getU32(f.data + 4);
      break;
  }
  return m;
}

namespace {
void sdoFrame(canid_t id, uint8_t cmd, uint16_t index, uint8_t sub, canfd_frame& out) {
  classic(id, 8, out);
  out.data[0] = cmd;
  putU16(out.data + 1, index);
  out.data[3] = sub;
}
uint8_t clampSize(uint8_t size) {
  return size < 1 ? 1 : (size > 4 ? 4 : size);
}
}  // namespace

void encodeSdoDownloadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                                canfd_frame& out) noexcept {
  size = clampSize(size);
  // ccs=1, n = 4 - size unused bytes, e = 1, s = 1: 0x23 (4 bytes), 0x27 (3), 0x2B (2), 0x2F (1).
  sdoFrame(sdoRxCobId(node), static_cast<uint8_t>(0x20 | ((4 - size) << 2) | 0x03), index, sub, out);
  for (uint8_t i = 0; i < size; ++i) out.data[4 + i] = static_cast<uint8_t>(value >> (8 * i));
}

void encodeSdoUploadRequest(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept {
  sdoFrame(sdoRxCobId(node), 0x40, index, sub, out);
}

void encodeSdoUploadSegmentRequest(uint8_t node, bool toggle, canfd_frame& out) noexcept {
  classic(sdoRxCobId(node), 8, out);
  out.data[0] = static_cast<uint8_t>(0x60 | (toggle ? 0x10 : 0));
}

void encodeSdoAbort(uint8_t node, uint16_t index, uint8_t sub, uint32_t code, bool from_server,
                    canfd_frame& out) noexcept {
  sdoFrame(from_server ? sdoTxCobId(node) : sdoRxCobId(node), 0x80, index, sub, out);
  putU32(out.data + 4, code);
}

void encodeSdoDownloadAck(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept {
  sdoFrame(sdoTxCobId(node), 0x60, index, sub, out);
}

void encodeSdoUploadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                              canfd_frame& out) noexcept {
  size = clampSize(size);
  sdoFrame(sdoTxCobId(node), static_cast<uint8_t>(0x40 | ((4 - size) << 2) | 0x03), index, sub, out);
  for (uint8_t i = 0; i < size; ++i) out.data[4 + i] = static_cast<uint8_t>(value >> (8 * i));
}

void encodeSdoUploadSegmentedInit(uint8_t node, uint16_t index, uint8_t sub, uint32_t total_size,
                                  canfd_frame& out) noexcept {
  sdoFrame(sdoTxCobId(node), 0x41, index, sub, out);
  putU32(out.data + 4, total_size);
}

void encodeSdoUploadSegment(uint8_t node, bool toggle, const uint8_t* data, uint8_t n, bool last,
                            canfd_frame& out) noexcept {
  if (n > 7) n = 7;
  classic(sdoTxCobId(node), 8, out);
  out.data[0] = static_cast<uint8_t>((toggle ? 0x10 : 0) | ((7 - n) << 1) | (last ? 1 : 0));
  if (n) std::memcpy(out.data + 1, data, n);
}

}  // namespace toro::canopen
