#pragma once
// SDO client for start-up configuration: blocking transfers with a timeout and a bounded number of
// retries (allocates; not for the control tick).
//
// A transfer that gets no answer within `timeout` is aborted on the wire (0x05040000) and, up to
// `retries` times, started again from its initiate request (expedited download/upload are
// idempotent; a segmented upload restarts from the first segment). Answers that cannot belong to
// the transfer in progress (an initiate response or abort for another object, a segment where an
// initiate response is awaited) are late answers to an earlier, timed-out request: they are skipped
// and counted (staleAnswers()), never taken as the answer of the next request.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "toro_can/can_bus.hpp"
#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

enum class SdoStatus : uint8_t { kOk, kTimeout, kAborted, kBusError, kProtocolError };
const char* toString(SdoStatus s) noexcept;

struct SdoResult {
  SdoStatus status = SdoStatus::kOk;
  uint32_t abortCode = 0;  ///< when Aborted (server's code) or Timeout/ProtocolError (code we sent)
  bool ok() const { return status == SdoStatus::kOk; }
  /// e.g. "node 3 object 0x6060:00: aborted 0x06090030 (invalid value for parameter)"
  std::string describe(uint8_t node, uint16_t index, uint8_t sub) const;
};

class SdoClient {
 public:
  using FrameSink = std::function<void(const toro::can::RxFrame&)>;
  /// Called before a retry: node, object, the attempt that is about to start (2..retries+1), and
  /// the number of attempts in all.
  using RetryNotice = std::function<void(uint8_t node, uint16_t index, uint8_t sub, int attempt, int of)>;
  SdoClient(toro::can::CanBus& bus, std::chrono::milliseconds timeout, int retries = 0);
  /// Frames received while waiting that are not the awaited SDO answer go here (heartbeats,
  /// boot-ups, EMCY) instead of being lost.
  void setOtherFrameSink(FrameSink sink) { sink_ = std::move(sink); }
  void setRetryNotice(RetryNotice notice) { notice_ = std::move(notice); }

  /// Expedited download of 1..4 bytes. On timeout the client sends abort 0x05040000.
  SdoResult download(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size);
  /// Upload (expedited or segmented); data receives the bytes.
  SdoResult upload(uint8_t node, uint16_t index, uint8_t sub, std::vector<uint8_t>& data);
  SdoResult uploadU32(uint8_t node, uint16_t index, uint8_t sub, uint32_t& value);

  uint64_t retriesDone() const noexcept { return retries_done_; }
  uint64_t staleAnswers() const noexcept { return stale_answers_; }

 private:
  enum class Expect : uint8_t { kDownloadAck, kUploadInitiate, kUploadSegment };
  // Waits for the server's answer on sdoTxCobId(node) that fits `expect` (for initiate answers and
  // aborts: the same index/sub); Timeout when none arrives within timeout_.
  SdoStatus await(uint8_t node, uint16_t index, uint8_t sub, Expect expect, SdoMessage& msg);
  SdoResult downloadOnce(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size);
  SdoResult uploadOnce(uint8_t node, uint16_t index, uint8_t sub, std::vector<uint8_t>& data);
  bool retry(uint8_t node, uint16_t index, uint8_t sub, const SdoResult& r, int attempt);
  toro::can::CanBus& bus_;
  std::chrono::milliseconds timeout_;
  int retries_;
  FrameSink sink_;
  RetryNotice notice_;
  uint64_t retries_done_ = 0;
  uint64_t stale_answers_ = 0;
};

}  // namespace toro::canopen
