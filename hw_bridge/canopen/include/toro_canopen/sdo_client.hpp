#pragma once
// SDO client for start-up configuration: blocking transfers with a timeout (allocates; not for the
// control tick).

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "toro_can/can_bus.hpp"
#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

enum class SdoStatus : uint8_t { Ok, Timeout, Aborted, BusError, ProtocolError };
const char* toString(SdoStatus s) noexcept;

struct SdoResult {
  SdoStatus status = SdoStatus::Ok;
  uint32_t abortCode = 0;  ///< when Aborted (server's code) or Timeout/ProtocolError (code we sent)
  bool ok() const { return status == SdoStatus::Ok; }
  /// e.g. "node 3 object 0x6060:00: aborted 0x06090030 (invalid value for parameter)"
  std::string describe(uint8_t node, uint16_t index, uint8_t sub) const;
};

class SdoClient {
 public:
  using FrameSink = std::function<void(const toro::can::RxFrame&)>;
  SdoClient(toro::can::CanBus& bus, std::chrono::milliseconds timeout);
  /// Frames received while waiting that are not the awaited SDO answer go here (heartbeats,
  /// boot-ups, EMCY) instead of being lost.
  void setOtherFrameSink(FrameSink sink) { sink_ = std::move(sink); }

  /// Expedited download of 1..4 bytes. On timeout the client sends abort 0x05040000.
  SdoResult download(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size);
  /// Upload (expedited or segmented); data receives the bytes.
  SdoResult upload(uint8_t node, uint16_t index, uint8_t sub, std::vector<uint8_t>& data);
  SdoResult uploadU32(uint8_t node, uint16_t index, uint8_t sub, uint32_t& value);

 private:
  // Waits for the server's answer on sdoTxCobId(node); false on timeout / bus failure.
  SdoStatus await(uint8_t node, SdoMessage& msg);
  toro::can::CanBus& bus_;
  std::chrono::milliseconds timeout_;
  FrameSink sink_;
};

}  // namespace toro::canopen
