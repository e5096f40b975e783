#include "toro_can/frame.hpp"

#include <cstring>

#include "toro/core/enum_table.hpp"

namespace toro::can {

const char* toString(CanStatus s) noexcept {
  return core::enumEntry<CanStatus::kIoError>(
      s, {"ok", "timeout", "would block (tx queue full)", "bad frame", "bus-off", "closed", "i/o error"},
      "unknown");
}

canid_t RxFrame::id() const noexcept {
  if (frame.can_id & CAN_ERR_FLAG) return frame.can_id & CAN_ERR_MASK;
  return (frame.can_id & CAN_EFF_FLAG) ? (frame.can_id & CAN_EFF_MASK) : (frame.can_id & CAN_SFF_MASK);
}

namespace {
constexpr uint8_t kFdLengths[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
}

bool isValidFdLength(std::size_t len) noexcept {
  for (uint8_t l : kFdLengths)
    if (l == len) return true;
  return false;
}

std::size_t fdPaddedLength(std::size_t len) noexcept {
  for (uint8_t l : kFdLengths)
    if (l >= len) return l;
  return 0;
}

uint8_t fdLengthToDlc(std::size_t len) noexcept {
  for (uint8_t i = 0; i < 16; ++i)
    if (kFdLengths[i] == len) return i;
  return 0xFF;
}

uint8_t dlcToLength(uint8_t dlc, FrameFormat fmt) noexcept {
  if (dlc > 15) return 0xFF;
  if (fmt == FrameFormat::kClassic) return dlc > 8 ? 8 : dlc;
  return kFdLengths[dlc];
}

CanStatus validateTxFrame(const canfd_frame& f, FrameFormat fmt) noexcept {
  if (f.can_id & CAN_ERR_FLAG) return CanStatus::kBadFrame;
  if (f.can_id & CAN_EFF_FLAG) {
    if ((f.can_id & ~(CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK)) != 0) return CanStatus::kBadFrame;
  } else if ((f.can_id & ~(CAN_RTR_FLAG | CAN_SFF_MASK)) != 0) {
    return CanStatus::kBadFrame;
  }
  if (fmt == FrameFormat::kClassic) return f.len <= CAN_MAX_DLEN ? CanStatus::kOk : CanStatus::kBadFrame;
  if (f.can_id & CAN_RTR_FLAG) return CanStatus::kBadFrame;  // FD has no remote frames
  return isValidFdLength(f.len) ? CanStatus::kOk : CanStatus::kBadFrame;
}

CanStatus buildFrame(canid_t id, bool extended, std::span<const uint8_t> payload, FrameFormat fmt, bool brs,
                     canfd_frame& out) noexcept {
  std::memset(&out, 0, sizeof(out));
  if (extended) {
    if (id > CAN_EFF_MASK) return CanStatus::kBadFrame;
    out.can_id = id | CAN_EFF_FLAG;
  } else {
    if (id > CAN_SFF_MASK) return CanStatus::kBadFrame;
    out.can_id = id;
  }
  if (fmt == FrameFormat::kClassic ? payload.size() > CAN_MAX_DLEN : !isValidFdLength(payload.size()))
    return CanStatus::kBadFrame;
  out.len = static_cast<uint8_t>(payload.size());
  if (!payload.empty()) std::memcpy(out.data, payload.data(), payload.size());
  if (fmt == FrameFormat::kFd) out.flags = static_cast<uint8_t>(CANFD_FDF | (brs ? CANFD_BRS : 0));
  return CanStatus::kOk;
}

bool filterMatches(const can_filter& filter, canid_t id) noexcept {
  const bool inverted = (filter.can_id & CAN_INV_FILTER) != 0;
  const canid_t fid = filter.can_id & ~CAN_INV_FILTER;
  const bool match = (id & filter.can_mask) == (fid & filter.can_mask);
  return inverted ? !match : match;
}

bool acceptFrame(std::span<const can_filter> filters, can_err_mask_t err_mask, canid_t id) noexcept {
  if (id & CAN_ERR_FLAG) return (id & err_mask & CAN_ERR_MASK) != 0;
  for (const can_filter& f : filters)
    if (filterMatches(f, id)) return true;
  return false;
}

FrameBits frameBits(bool extended, std::size_t len, FrameFormat fmt, bool brs) noexcept {
  FrameBits b;
  const uint32_t n8 = static_cast<uint32_t>(len) * 8U;
  if (fmt == FrameFormat::kClassic) {
    const uint32_t g = (extended ? 54U : 34U) + n8;
    b.nominalBits = g + (g - 1U) / 4U + 13U;
    return b;
  }
  const uint32_t arb = extended ? 36U : 17U;
  const uint32_t dyn = arb + 5U + n8;  // SOF..end of data field
  const uint32_t stuffTotal = (dyn - 1U) / 4U;
  const uint32_t stuffArb = (arb - 1U) / 4U;
  const uint32_t crc = len > 16 ? 21U : 17U;
  const uint32_t fixedStuff = len > 16 ? 7U : 6U;
  const uint32_t dataPhase = 5U + n8 + (stuffTotal - stuffArb) + 4U + crc + fixedStuff + 1U;
  const uint32_t nominalPhase = arb + stuffArb + 12U;
  if (brs) {
    b.nominalBits = nominalPhase;
    b.dataBits = dataPhase;
  } else {
    b.nominalBits = nominalPhase + dataPhase;
  }
  return b;
}

FrameBits frameBits(const canfd_frame& f, FrameFormat fmt) noexcept {
  return frameBits((f.can_id & CAN_EFF_FLAG) != 0, f.len, fmt,
                   fmt == FrameFormat::kFd && (f.flags & CANFD_BRS));
}

std::chrono::nanoseconds frameDuration(const FrameBits& bits, uint32_t nominal_bitrate,
                                       uint32_t data_bitrate) noexcept {
  if (nominal_bitrate == 0) return std::chrono::nanoseconds{0};
  // Rounded up to the nanosecond so that summed bus time never underestimates load.
  const uint64_t nomNs =
      (static_cast<uint64_t>(bits.nominalBits) * 1'000'000'000ULL + nominal_bitrate - 1) / nominal_bitrate;
  uint64_t dataNs = 0;
  if (bits.dataBits) {
    const uint32_t rate = data_bitrate ? data_bitrate : nominal_bitrate;
    dataNs = (static_cast<uint64_t>(bits.dataBits) * 1'000'000'000ULL + rate - 1) / rate;
  }
  return std::chrono::nanoseconds{static_cast<int64_t>(nomNs + dataNs)};
}

}  // namespace toro::can
