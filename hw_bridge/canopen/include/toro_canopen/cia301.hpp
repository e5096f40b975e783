#pragma once
// CiA 301 (CANopen application layer) codecs: predefined connection set, NMT, SYNC, heartbeat,
// EMCY and SDO (expedited + segmented upload). Pure functions on the kernel frame struct: no
// allocation, no exceptions (real-time safe).

#include <cstdint>

#include "toro_can/frame.hpp"

namespace toro::canopen {

using toro::can::FrameFormat;

// ---- predefined connection set (CiA 301 §7.3.5) ----
constexpr canid_t kNmtCobId = 0x000;
constexpr canid_t kSyncCobId = 0x080;
constexpr canid_t emcyCobId(uint8_t node) {
  return 0x080u + node;
}
/// pdo: 1..4
constexpr canid_t tpdoCobId(int pdo, uint8_t node) {
  return 0x180u + 0x100u * static_cast<canid_t>(pdo - 1) + node;
}
constexpr canid_t rpdoCobId(int pdo, uint8_t node) {
  return 0x200u + 0x100u * static_cast<canid_t>(pdo - 1) + node;
}
constexpr canid_t sdoTxCobId(uint8_t node) {
  return 0x580u + node;
}  ///< server -> client
constexpr canid_t sdoRxCobId(uint8_t node) {
  return 0x600u + node;
}  ///< client -> server
constexpr canid_t heartbeatCobId(uint8_t node) {
  return 0x700u + node;
}
constexpr bool isValidNodeId(unsigned n) {
  return n >= 1 && n <= 127;
}

// ---- NMT ----
enum class NmtCommand : uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
enum class NmtState : uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F
};
const char* toString(NmtState s) noexcept;

/// NMT command frame (classic, 2 bytes: command, node; node 0 = all nodes).
void encodeNmt(NmtCommand cmd, uint8_t node, canfd_frame& out) noexcept;
bool decodeNmt(const canfd_frame& f, NmtCommand& cmd, uint8_t& node) noexcept;
/// SYNC without counter (classic, 0 bytes).
void encodeSync(canfd_frame& out) noexcept;
/// Heartbeat / boot-up (classic, 1 byte: NMT state).
void encodeHeartbeat(uint8_t node, NmtState state, canfd_frame& out) noexcept;
/// False when the frame is not a well-formed heartbeat (id range, length 1, known state).
bool decodeHeartbeat(const canfd_frame& f, uint8_t& node, NmtState& state) noexcept;

// ---- EMCY (CiA 301 §7.2.7): error code u16, error register u8, 5 vendor bytes ----
struct Emergency {
  uint8_t node = 0;
  uint16_t errorCode = 0;  ///< 0x0000 = error reset / no error
  uint8_t errorRegister = 0;
  uint8_t vendor[5]{};
};
void encodeEmergency(const Emergency& e, canfd_frame& out) noexcept;
bool decodeEmergency(const canfd_frame& f, Emergency& out) noexcept;

// ---- SDO ----
/// CiA 301 SDO abort codes (§7.2.4.3.17).
enum class SdoAbortCode : uint32_t {
  kToggleBit = 0x05030000,
  kTimeout = 0x05040000,
  kInvalidCommand = 0x05040001,
  kOutOfMemory = 0x05040005,
  kUnsupportedAccess = 0x06010000,
  kWriteOnly = 0x06010001,
  kReadOnly = 0x06010002,
  kNoObject = 0x06020000,
  kNotMappable = 0x06040041,
  kPdoLengthExceeded = 0x06040042,
  kParameterIncompatible = 0x06040043,
  kHardwareError = 0x06060000,
  kLengthMismatch = 0x06070010,
  kLengthTooHigh = 0x06070012,
  kLengthTooLow = 0x06070013,
  kNoSubIndex = 0x06090011,
  kInvalidValue = 0x06090030,
  kValueTooHigh = 0x06090031,
  kValueTooLow = 0x06090032,
  kGeneralError = 0x08000000,
  kDataTransfer = 0x08000020,
  kLocalControl = 0x08000021,
  kDeviceState = 0x08000022,
};
/// Human-readable meaning of an abort code (CiA 301 table); "unknown SDO abort code" otherwise.
const char* sdoAbortDescription(uint32_t code) noexcept;

/// What one SDO frame (either direction) says.
struct SdoMessage {
  enum class Kind : uint8_t {
    kInvalid,
    // client -> server
    kDownloadInitiate,  ///< expedited when `expedited`, else segmented with `size`
    kDownloadSegment,
    kUploadInitiate,
    kUploadSegmentRequest,
    // server -> client
    kDownloadInitiateAck,
    kDownloadSegmentAck,
    kUploadInitiateResponse,  ///< expedited (data/size) or segmented (size)
    kUploadSegment,
    // both
    kAbort,
  };
  Kind kind = Kind::kInvalid;
  uint16_t index = 0;
  uint8_t subIndex = 0;
  bool expedited = false;
  bool sizeIndicated = false;
  uint32_t size = 0;  ///< bytes (expedited: 1..4; segmented initiate: total size)
  uint8_t data[7]{};  ///< expedited: data[0..3]; segment: data[0..n-1]
  uint8_t segmentLength = 0;
  bool toggle = false;
  bool last = false;  ///< segment: no more segments (c bit)
  uint32_t abortCode = 0;
  /// Expedited value as little-endian unsigned (size bytes).
  uint32_t value() const noexcept;
};

/// Decode an SDO frame. `fromServer` chooses the command-specifier table (scs vs ccs). Requires a
/// classic 8-byte frame; anything else is Kind::kInvalid.
SdoMessage decodeSdo(const canfd_frame& f, bool from_server) noexcept;

// Client -> server requests (frames on sdoRxCobId(node)).
/// Expedited download of `size` (1..4) little-endian bytes of `value`.
void encodeSdoDownloadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                                canfd_frame& out) noexcept;
void encodeSdoUploadRequest(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept;
void encodeSdoUploadSegmentRequest(uint8_t node, bool toggle, canfd_frame& out) noexcept;
/// Abort (either direction): fromServer selects the COB-ID.
void encodeSdoAbort(uint8_t node, uint16_t index, uint8_t sub, uint32_t code, bool from_server,
                    canfd_frame& out) noexcept;
// Server -> client responses (frames on sdoTxCobId(node)).
void encodeSdoDownloadAck(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept;
void encodeSdoUploadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                              canfd_frame& out) noexcept;
void encodeSdoUploadSegmentedInit(uint8_t node, uint16_t index, uint8_t sub, uint32_t total_size,
                                  canfd_frame& out) noexcept;
/// n = 1..7 bytes, last = no more segments.
void encodeSdoUploadSegment(uint8_t node, bool toggle, const uint8_t* data, uint8_t n, bool last,
                            canfd_frame& out) noexcept;

// Little-endian helpers.
inline void putU16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void putU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline uint16_t getU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline uint32_t getU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

/// True for a data frame with an 11-bit identifier (no extended, error or remote flag): the only kind the
/// CANopen codecs here decode.
inline bool isStdDataFrame(const canfd_frame& f) noexcept {
  return (f.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG | CAN_RTR_FLAG)) == 0;
}

}  // namespace toro::canopen
