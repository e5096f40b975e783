#pragma once
// CAN / CAN FD frame helpers shared by every bus implementation. Frames are the kernel's own
// `struct canfd_frame` (a classic frame is carried in the same struct with len <= 8), so the bytes a
// SocketCAN socket reads and the bytes the user-space bus carries are identical.
//
// Everything here is a pure function: no allocation, no exceptions, no system calls (real-time safe).

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

namespace toro::can {

/// Result of every per-tick bus operation (no exceptions on the per-tick path).
enum class CanStatus : uint8_t {
  kOk = 0,
  kTimeout,     ///< nothing received within the timeout
  kWouldBlock,  ///< transmit queue full; frame not sent
  kBadFrame,    ///< frame rejected by validation (id, length, flags)
  kBusOff,      ///< controller is bus-off; nothing can be sent
  kClosed,      ///< peer/hub went away or bus not open
  kIoError,     ///< unexpected system-call failure
};
const char* toString(CanStatus s) noexcept;

enum class FrameFormat : uint8_t { kClassic, kFd };

/// A frame to send with its format (one element of CanBus::sendBatch).
struct TxFrame {
  canfd_frame frame{};
  FrameFormat format = FrameFormat::kClassic;
};

/// A received frame with its monotonic receive timestamp.
struct RxFrame {
  canfd_frame frame{};
  FrameFormat format = FrameFormat::kClassic;
  std::chrono::steady_clock::time_point stamp{};
  bool isError() const noexcept { return (frame.can_id & CAN_ERR_FLAG) != 0; }
  canid_t id() const noexcept;  ///< identifier without flag bits
};

/// True when `len` is a length a CAN FD frame can carry (0..8, 12, 16, 20, 24, 32, 48, 64).
bool isValidFdLength(std::size_t len) noexcept;
/// Smallest valid CAN FD length >= len (len <= 64), 0xFF... returns 0 when len > 64.
std::size_t fdPaddedLength(std::size_t len) noexcept;
/// ISO 11898-1 DLC code for a valid FD length (0..15); 0xFF when the length is invalid.
uint8_t fdLengthToDlc(std::size_t len) noexcept;
/// Payload length for a DLC code (classic: 9..15 mean 8; FD: table). 0xFF for dlc > 15.
uint8_t dlcToLength(uint8_t dlc, FrameFormat fmt) noexcept;

/// Fill `out` with a data frame. `id` is an 11-bit identifier unless `extended` (29-bit).
/// Classic: len <= 8. FD: len must be a valid FD length; `brs` selects the data bitrate.
CanStatus buildFrame(canid_t id, bool extended, std::span<const uint8_t> payload, FrameFormat fmt, bool brs,
                     canfd_frame& out) noexcept;

/// Checks a frame before transmission: identifier range, no error flag, length valid for format.
CanStatus validateTxFrame(const canfd_frame& f, FrameFormat fmt) noexcept;

/// Kernel CAN_RAW filter semantics for one filter: (id & mask) == (filter.id & mask), inverted when
/// CAN_INV_FILTER is set in filter.can_id. `id` is the frame's can_id including EFF/RTR flags.
bool filterMatches(const can_filter& filter, canid_t id) noexcept;

/// Kernel CAN_RAW delivery decision: error frames pass when (id & errMask & CAN_ERR_MASK) != 0;
/// data frames pass when any filter matches (an empty filter list receives no data frames).
bool acceptFrame(std::span<const can_filter> filters, can_err_mask_t err_mask, canid_t id) noexcept;

/// Bit count of one frame on the wire, split into the part sent at the nominal (arbitration) bitrate
/// and the part sent at the data bitrate (zero for classic frames and FD frames without BRS).
/// Model (ISO 11898-1:2015), worst-case dynamic stuffing:
///  classic: SOF..CRC stuffable region g = 34 (11-bit id) / 54 (29-bit) + 8n bits,
///           stuff = floor((g - 1) / 4), plus CRC delim, ACK, ACK delim, EOF(7), IFS(3) = 13 bits.
///  FD:      arbitration SOF..BRS = 17 (11-bit) / 36 (29-bit) bits at nominal rate, then ESI + DLC(4)
///           + 8n data at data rate; dynamic stuff = floor((arb + 5 + 8n - 1) / 4) of which
///           floor((arb - 1) / 4) fall in the arbitration phase; stuff count (4) + CRC 17 (n <= 16) or
///           21 (n > 16) + fixed stuff bits 6 / 7 + CRC delimiter at data rate; ACK, ACK delim,
///           EOF(7), IFS(3) = 12 bits at nominal rate.
struct FrameBits {
  uint32_t nominalBits = 0;
  uint32_t dataBits = 0;
};
FrameBits frameBits(bool extended, std::size_t len, FrameFormat fmt, bool brs) noexcept;
FrameBits frameBits(const canfd_frame& f, FrameFormat fmt) noexcept;

/// Time the frame occupies the bus. Bitrates in bit/s (> 0).
std::chrono::nanoseconds frameDuration(const FrameBits& bits, uint32_t nominal_bitrate,
                                       uint32_t data_bitrate) noexcept;

}  // namespace toro::can
