#pragma once
// The bus interface every CAN user (CANopen master, drive emulator) talks to, and the factory that
// picks SocketCAN or the user-space bus from configuration.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "toro_can/error_frame.hpp"
#include "toro_can/frame.hpp"

namespace toro::can {

/// Counters kept by every bus implementation (monotonic, never reset).
struct BusCounters {
  uint64_t txFrames = 0;
  uint64_t rxFrames = 0;       ///< data frames delivered to the caller
  uint64_t rxErrorFrames = 0;  ///< error frames delivered to the caller
  uint64_t rxFiltered = 0;     ///< frames discarded by filters / error mask
  uint64_t txWouldBlock = 0;
  uint64_t txRejected = 0;   ///< validation failures and bus-off refusals
  uint64_t rxMalformed = 0;  ///< messages of wrong size from the medium
};

/// A CAN / CAN FD bus endpoint.
///
/// Real-time promise for send() / receive() / state(): no heap allocation, no exceptions, bounded
/// work; receive() blocks at most `timeout` (poll()), send() never blocks.
class CanBus {
 public:
  virtual ~CanBus() = default;
  /// Queue one frame. Error frames (CAN_ERR_FLAG) and invalid lengths are refused with BadFrame;
  /// a bus-off controller refuses with BusOff; a full queue gives WouldBlock.
  virtual CanStatus send(const canfd_frame& frame, FrameFormat fmt) noexcept = 0;
  /// Queue frames[0..n) in this order, with the result of each in status[i] (exactly what n send()
  /// calls in a row would give, counters included); returns how many were queued (Ok). The default
  /// calls send() n times; the user-space bus hands them to the medium in one system call (sendmmsg)
  /// per kSendBatch frames. Same real-time promise as send(): no allocation, never blocks, O(n).
  virtual std::size_t sendBatch(const TxFrame* frames, std::size_t n, CanStatus* status) noexcept;
  /// Receive one frame that passes the filters (data) or the error mask (error frames), waiting at
  /// most `timeout` (0 = just poll). Error frames that pass the error mask update state() before
  /// they are returned; masked ones are invisible (as with SocketCAN).
  virtual CanStatus receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept = 0;
  /// The file descriptor that becomes readable (poll POLLIN) when receive() has something, so that a
  /// process serving several buses can sleep on all of them at once; -1 when there is none (the
  /// in-process memory bus): such a caller must poll receive() instead.
  virtual int pollFd() const noexcept { return -1; }
  /// Controller state decoded from the error frames seen so far.
  virtual BusState state() const noexcept { return tracker_.state(); }
  virtual void acknowledgeRestart() noexcept { tracker_.acknowledgeRestart(); }
  const BusCounters& counters() const noexcept { return counters_; }
  const std::string& name() const noexcept { return name_; }

 protected:
  explicit CanBus(std::string name) : name_(std::move(name)) {}
  /// Bookkeeping shared by implementations for every frame read from the medium; returns true when
  /// the frame must be delivered to the caller. Real-time safe.
  bool admitRx(RxFrame& rx, const std::vector<can_filter>& filters, can_err_mask_t err_mask) noexcept;
  /// Shared validation for send(); returns Ok when the frame may go to the medium.
  CanStatus admitTx(const canfd_frame& frame, FrameFormat fmt) noexcept;

  BusStateTracker tracker_;
  BusCounters counters_;
  std::string name_;
};

/// Fault injection for the user-space bus hub (ignored by SocketCAN).
struct FaultConfig {
  double dropProbability = 0.0;            ///< [0, 1] per frame, drawn from a seeded generator
  uint32_t dropEveryNth = 0;               ///< 0 = off; otherwise every Nth frame on the bus is dropped
  uint64_t seed = 1;                       ///< seed of the deterministic drop generator
  std::chrono::nanoseconds extraDelay{0};  ///< added latency after the frame's bus time
};

struct BusConfig {
  enum class Kind : uint8_t { kSocketCan, kUserSpace };
  Kind kind = Kind::kUserSpace;
  /// SocketCAN: interface name (can0). User-space: bus name (one hub per name).
  std::string name = "can0";
  /// Data-frame filters (kernel semantics). Default: accept everything.
  std::vector<can_filter> filters{{0U, 0U}};
  can_err_mask_t errorMask = CAN_ERR_MASK;
  uint32_t nominalBitrate = 1'000'000;  ///< bit/s (user-space pacing; SocketCAN: set with `ip link`)
  uint32_t dataBitrate = 5'000'000;     ///< bit/s, CAN FD data phase
  /// User-space: directory for the hub socket; empty = Linux abstract namespace "@toro_can/<name>".
  std::string runDir;
  /// User-space: run a hub thread inside this process (the bus medium); other processes attach.
  bool startHub = false;
  FaultConfig faults;  ///< user-space hub faults (only when startHub)
  /// User-space hub: deliver due frames at most once per quantum (0 = each at the end of its bus
  /// time). Fewer wake-ups of the hub and of every receiver (they get frames in batches), at the cost
  /// of up to one quantum of extra latency per frame; the bus-time accounting is unchanged.
  std::chrono::nanoseconds deliveryQuantum{0};
  std::size_t hubQueueCapacity = 4096;
};

/// Open a bus. Start-up only: throws std::runtime_error naming the bus and the cause (e.g. AF_CAN not
/// supported by this kernel, hub not running).
std::unique_ptr<CanBus> makeBus(const BusConfig& cfg);

const char* toString(BusConfig::Kind k) noexcept;

}  // namespace toro::can
