#include "toro_canopen/sdo_client.hpp"

#include <cstdio>

#include "toro/core/enum_table.hpp"

namespace toro::canopen {

using toro::can::CanStatus;
using Clock = std::chrono::steady_clock;

const char* toString(SdoStatus s) noexcept {
  return core::enumEntry<SdoStatus::kProtocolError>(
      s, {"ok", "timeout", "aborted", "bus error", "protocol error"}, "unknown");
}

std::string SdoResult::describe(uint8_t node, uint16_t index, uint8_t sub) const {
  char buf[256];
  if (status == SdoStatus::kOk) {
    std::snprintf(buf, sizeof(buf), "node %u object 0x%04X:%02X: ok", node, index, sub);
  } else {
    std::snprintf(buf, sizeof(buf), "node %u object 0x%04X:%02X: %s 0x%08X (%s)", node, index, sub,
                  toString(status), abortCode, sdoAbortDescription(abortCode));
  }
  return buf;
}

SdoClient::SdoClient(toro::can::CanBus& bus, std::chrono::milliseconds timeout, int retries)
    : bus_(bus), timeout_(timeout), retries_(retries < 0 ? 0 : retries) {}

SdoStatus SdoClient::await(uint8_t node, uint16_t index, uint8_t sub, Expect expect, SdoMessage& msg) {
  const auto deadline = Clock::now() + timeout_;
  toro::can::RxFrame rx;
  for (;;) {
    const auto now = Clock::now();
    if (now >= deadline) return SdoStatus::kTimeout;
    const CanStatus s = bus_.receive(rx, deadline - now);
    if (s == CanStatus::kTimeout) return SdoStatus::kTimeout;
    if (s != CanStatus::kOk) return SdoStatus::kBusError;
    if (rx.isError() || rx.id() != sdoTxCobId(node)) {
      if (sink_) sink_(rx);
      continue;
    }
    const SdoMessage m = decodeSdo(rx.frame, true);
    bool fits = false;
    switch (m.kind) {
      case SdoMessage::Kind::kAbort:
        // In a segmented transfer the server may abort with its own idea of the object.
        fits = expect == Expect::kUploadSegment || (m.index == index && m.subIndex == sub);
        break;
      case SdoMessage::Kind::kDownloadInitiateAck:
        fits = expect == Expect::kDownloadAck && m.index == index && m.subIndex == sub;
        break;
      case SdoMessage::Kind::kUploadInitiateResponse:
        fits = expect == Expect::kUploadInitiate && m.index == index && m.subIndex == sub;
        break;
      case SdoMessage::Kind::kUploadSegment:
        fits = expect == Expect::kUploadSegment;
        break;
      default:
        fits = true;  // not an answer we know: the caller reports a protocol error
        break;
    }
    if (!fits) {
      ++stale_answers_;  // late answer to an earlier (timed-out) request
      continue;
    }
    msg = m;
    return SdoStatus::kOk;
  }
}

bool SdoClient::retry(uint8_t node, uint16_t index, uint8_t sub, const SdoResult& r, int attempt) {
  if (r.status != SdoStatus::kTimeout || attempt > retries_) return false;
  ++retries_done_;
  if (notice_) notice_(node, index, sub, attempt + 1, retries_ + 1);
  return true;
}

SdoResult SdoClient::download(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
  for (int attempt = 1;; ++attempt) {
    const SdoResult r = downloadOnce(node, index, sub, value, size);
    if (!retry(node, index, sub, r, attempt)) return r;
  }
}

SdoResult SdoClient::upload(uint8_t node, uint16_t index, uint8_t sub, std::vector<uint8_t>& data) {
  for (int attempt = 1;; ++attempt) {
    const SdoResult r = uploadOnce(node, index, sub, data);
    if (!retry(node, index, sub, r, attempt)) return r;
  }
}

SdoResult SdoClient::downloadOnce(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
  canfd_frame f;
  encodeSdoDownloadExpedited(node, index, sub, value, size, f);
  if (bus_.send(f, toro::can::FrameFormat::kClassic) != CanStatus::kOk) return {SdoStatus::kBusError, 0};
  SdoMessage m;
  const SdoStatus st = await(node, index, sub, Expect::kDownloadAck, m);
  if (st == SdoStatus::kTimeout) {
    encodeSdoAbort(node, index, sub, static_cast<uint32_t>(SdoAbortCode::kTimeout), false, f);
    bus_.send(f, toro::can::FrameFormat::kClassic);
    return {SdoStatus::kTimeout, static_cast<uint32_t>(SdoAbortCode::kTimeout)};
  }
  if (st != SdoStatus::kOk) return {st, 0};
  if (m.kind == SdoMessage::Kind::kAbort) return {SdoStatus::kAborted, m.abortCode};
  if (m.kind != SdoMessage::Kind::kDownloadInitiateAck) {
    encodeSdoAbort(node, index, sub, static_cast<uint32_t>(SdoAbortCode::kInvalidCommand), false, f);
    bus_.send(f, toro::can::FrameFormat::kClassic);
    return {SdoStatus::kProtocolError, static_cast<uint32_t>(SdoAbortCode::kInvalidCommand)};
  }
  return {SdoStatus::kOk, 0};
}

SdoResult SdoClient::uploadOnce(uint8_t node, uint16_t index, uint8_t sub, std::vector<uint8_t>& data) {
  data.clear();
  canfd_frame f;
  auto fail = [&](SdoStatus st, SdoAbortCode code) {
    encodeSdoAbort(node, index, sub, static_cast<uint32_t>(code), false, f);
    bus_.send(f, toro::can::FrameFormat::kClassic);
    return SdoResult{st, static_cast<uint32_t>(code)};
  };
  encodeSdoUploadRequest(node, index, sub, f);
  if (bus_.send(f, toro::can::FrameFormat::kClassic) != CanStatus::kOk) return {SdoStatus::kBusError, 0};
  SdoMessage m;
  SdoStatus st = await(node, index, sub, Expect::kUploadInitiate, m);
  if (st == SdoStatus::kTimeout) return fail(SdoStatus::kTimeout, SdoAbortCode::kTimeout);
  if (st != SdoStatus::kOk) return {st, 0};
  if (m.kind == SdoMessage::Kind::kAbort) return {SdoStatus::kAborted, m.abortCode};
  if (m.kind != SdoMessage::Kind::kUploadInitiateResponse)
    return fail(SdoStatus::kProtocolError, SdoAbortCode::kInvalidCommand);
  if (m.expedited) {
    data.assign(m.data, m.data + m.size);
    return {SdoStatus::kOk, 0};
  }
  const uint32_t total = m.size;
  bool toggle = false;
  // Bounded: a segment carries >= 1 byte, and the announced size caps the transfer.
  for (uint32_t guard = 0; guard < 1u + total; ++guard) {
    encodeSdoUploadSegmentRequest(node, toggle, f);
    if (bus_.send(f, toro::can::FrameFormat::kClassic) != CanStatus::kOk) return {SdoStatus::kBusError, 0};
    st = await(node, index, sub, Expect::kUploadSegment, m);
    if (st == SdoStatus::kTimeout) return fail(SdoStatus::kTimeout, SdoAbortCode::kTimeout);
    if (st != SdoStatus::kOk) return {st, 0};
    if (m.kind == SdoMessage::Kind::kAbort) return {SdoStatus::kAborted, m.abortCode};
    if (m.kind != SdoMessage::Kind::kUploadSegment)
      return fail(SdoStatus::kProtocolError, SdoAbortCode::kInvalidCommand);
    if (m.toggle != toggle) return fail(SdoStatus::kProtocolError, SdoAbortCode::kToggleBit);
    data.insert(data.end(), m.data, m.data + m.segmentLength);
    if (m.sizeIndicated && data.size() > total)
      return fail(SdoStatus::kProtocolError, SdoAbortCode::kLengthTooHigh);
    if (m.last) {
      if (total != 0 && data.size() != total)
        return fail(SdoStatus::kProtocolError, SdoAbortCode::kLengthMismatch);
      return {SdoStatus::kOk, 0};
    }
    toggle = !toggle;
  }
  return fail(SdoStatus::kProtocolError, SdoAbortCode::kLengthTooHigh);
}

SdoResult SdoClient::uploadU32(uint8_t node, uint16_t index, uint8_t sub, uint32_t& value) {
  std::vector<uint8_t> d;
  SdoResult r = upload(node, index, sub, d);
  if (!r.ok()) return r;
  if (d.empty() || d.size() > 4)
    return {SdoStatus::kProtocolError, static_cast<uint32_t>(SdoAbortCode::kLengthMismatch)};
  value = 0;
  for (std::size_t i = 0; i < d.size(); ++i) value |= static_cast<uint32_t>(d[i]) << (8 * i);
  return r;
}

}  // namespace toro::canopen
