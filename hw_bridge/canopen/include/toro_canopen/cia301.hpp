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
  Start = 0x01,
  Stop = 0x02,
  EnterPreOperational = 0x80,
  ResetNode = 0x81,
  ResetCommunication = 0x82,
};
enum class NmtState : uint8_t { BootUp = 0x00, Stopped = 0x04, Operational = 0x05, PreOperational = 0x7F };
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
  ToggleBit = 0x05030000,
  Timeout = 0x05040000,
  InvalidCommand = 0x05040001,
  OutOfMemory = 0x05040005,
  UnsupportedAccess = 0x06010000,
  WriteOnly = 0x06010001,
  ReadOnly = 0x06010002,
  NoObject = 0x06020000,
  NotMappable = 0x06040041,
  PdoLengthExceeded = 0x06040042,
  ParameterIncompatible = 0x06040043,
  HardwareError = 0x06060000,
  LengthMismatch = 0x06070010,
  LengthTooHigh = 0x06070012,
  LengthTooLow = 0x06070013,
  NoSubIndex = 0x06090011,
  InvalidValue = 0x06090030,
  ValueTooHigh = 0x06090031,
  ValueTooLow = 0x06090032,
  GeneralError = 0x08000000,
  DataTransfer = 0x08000020,
  LocalControl = 0x08000021,
  DeviceState = 0x08000022,
};
/// Human-readable meaning of an abort code (CiA 301 table); "unknown SDO abort code" otherwise.
const char* sdoAbortDescription(uint32_t code) noexcept;

/// What one SDO frame (either direction) says.
struct SdoMessage {
  enum class Kind : uint8_t {
    Invalid,
    // client -> server
    DownloadInitiate,  ///< expedited when `expedited`, else segmented with `size`
    DownloadSegment,
    UploadInitiate,
    UploadSegmentRequest,
    // server -> client
    DownloadInitiateAck,
    DownloadSegmentAck,
    UploadInitiateResponse,  ///< expedited (data/size) or segmented (size)
    UploadSegment,
    // both
    Abort,
  };
  Kind kind = Kind::Invalid;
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
/// classic 8-byte frame; anything else is Kind::Invalid.
SdoMessage decodeSdo(const canfd_frame& f, bool fromServer) noexcept;

// Client -> server requests (frames on sdoRxCobId(node)).
/// Expedited download of `size` (1..4) little-endian bytes of `value`.
void encodeSdoDownloadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                                canfd_frame& out) noexcept;
void encodeSdoUploadRequest(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept;
void encodeSdoUploadSegmentRequest(uint8_t node, bool toggle, canfd_frame& out) noexcept;
/// Abort (either direction): fromServer selects the COB-ID.
void encodeSdoAbort(uint8_t node, uint16_t index, uint8_t sub, uint32_t code, bool fromServer,
                    canfd_frame& out) noexcept;
// Server -> client responses (frames on sdoTxCobId(node)).
void encodeSdoDownloadAck(uint8_t node, uint16_t index, uint8_t sub, canfd_frame& out) noexcept;
void encodeSdoUploadExpedited(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                              canfd_frame& out) noexcept;
void encodeSdoUploadSegmentedInit(uint8_t node, uint16_t index, uint8_t sub, uint32_t totalSize,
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

}  // namespace toro::canopen
