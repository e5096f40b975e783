#pragma once
// User-space CAN bus: processes on one machine share a broadcast medium through a hub reached over an
// AF_UNIX SOCK_SEQPACKET socket (frame boundaries kept). Every message on the socket is exactly
// CAN_MTU (classic) or CANFD_MTU (FD) bytes of the kernel's frame struct; control messages to the
// hub (fault injection) have their own size (sizeof(HubControlMessage)).
//
// The hub is the medium: it serialises frames in arrival order, gives each frame its bus time from
// the bit-time model of frame.hpp (nominal + data bitrate), delivers it to every other attached
// endpoint when its bus time has elapsed (never back to the sender, like SocketCAN's default), and
// applies faults: drop (probability with a seeded generator / every Nth), extra delay, injected error
// frames and bus-off (stop delivering + CAN_ERR_BUSOFF error frame to everybody; leaving bus-off
// sends CAN_ERR_RESTARTED).
//
// System calls per frame: the hub drains an endpoint with recvmmsg and delivers every frame that is due
// with one sendmmsg per receiver (kUserSpaceBatch at a time); an endpoint sends a cycle's frames with
// one sendmmsg (sendBatch). The socket calls, not the frames, are what the hub and its peers pay for.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "toro_can/can_bus.hpp"

namespace toro::can {

/// Frames one system call moves: the hub reads up to this many messages of one endpoint with one
/// recvmmsg and hands up to this many due frames to each receiver with one sendmmsg; an endpoint's
/// sendBatch() submits up to this many with one sendmmsg. Larger bursts take more calls, in order.
inline constexpr std::size_t kUserSpaceBatch = 64;

/// Socket send buffer requested for every user-space bus socket (endpoint -> hub and hub -> endpoint):
/// frames a stalled receiver has not read yet stay queued instead of being refused (see the .cpp).
inline constexpr int kUserSpaceSendBufferBytes = 1 << 20;

/// Wire format of a hub control message (24 bytes, distinct from CAN_MTU / CANFD_MTU).
struct HubControlMessage {
  static constexpr uint32_t kMagic = 0x42484354;  // "TCHB"
  enum Op : uint32_t { kSetBusOff = 1, kInjectError = 2, kSetDropEveryNth = 3, kSetDropProbabilityPpm = 4 };
  uint32_t magic = kMagic;
  uint32_t op = 0;
  uint32_t arg = 0;             ///< bus-off flag / error class / N / ppm
  uint8_t data[CAN_ERR_DLC]{};  ///< error frame data for InjectError
  uint32_t reserved = 0;
};
static_assert(sizeof(HubControlMessage) == 24);

/// Socket address of a named bus (abstract namespace when runDir is empty).
std::string hubAddressDescription(const std::string& bus_name, const std::string& run_dir);

struct HubStats {
  uint64_t framesOnBus = 0;      ///< frames that occupied the bus (including dropped ones)
  uint64_t framesDelivered = 0;  ///< per-receiver deliveries
  uint64_t framesDropped = 0;    ///< by fault injection
  uint64_t framesRefusedBusOff = 0;
  uint64_t deliveryOverflows = 0;  ///< receiver socket full
  uint64_t queueOverflows = 0;     ///< frames (or error frames) refused by a full hub queue
  uint64_t malformed = 0;
  uint64_t nominalBits = 0;              ///< sum of bits at nominal rate
  uint64_t dataBits = 0;                 ///< sum of bits at data rate
  std::chrono::nanoseconds busyTime{0};  ///< sum of frame durations (bus-time accounting)
  std::size_t maxQueueDepth = 0;         ///< frames waiting for their bus slot (pacing evidence)
  std::size_t clients = 0;
};

/// The medium of one named user-space bus. Start-up objects (constructor binds, may throw).
class UserSpaceBusHub {
 public:
  /// Binds the hub socket for `cfg.name`. Throws std::runtime_error when the name is taken or the
  /// socket cannot be created.
  explicit UserSpaceBusHub(const BusConfig& cfg);
  ~UserSpaceBusHub();
  UserSpaceBusHub(const UserSpaceBusHub&) = delete;
  UserSpaceBusHub& operator=(const UserSpaceBusHub&) = delete;

  void start();  ///< starts the hub thread
  void stop();   ///< stops and joins the thread (also in the destructor)

  HubStats stats() const;
  void setFaults(const FaultConfig& f);
  /// Deliver an error frame to every endpoint now.
  void injectErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC]);
  /// Enter (true) or leave (false) bus-off.
  void setBusOff(bool bus_off);

 private:
  struct Pending {
    canfd_frame frame;
    uint8_t size;
    int sender;  // client slot, -1 = hub-generated (error frames)
    std::chrono::steady_clock::time_point deliverAt;
  };
  // The frames waiting for their bus slot: a ring allocated with the hub (queue capacity + room for
  // the error frames put in front), so the per-frame path never allocates (a std::deque did, every few
  // frames). Indexing from the front, oldest first.
  class PendingRing {
   public:
    explicit PendingRing(std::size_t capacity) : slots_(capacity) {}
    std::size_t size() const noexcept { return size_; }
    bool empty() const noexcept { return size_ == 0; }
    Pending& operator[](std::size_t i) noexcept { return slots_[(head_ + i) % slots_.size()]; }
    Pending& front() noexcept { return (*this)[0]; }
    bool pushBack(const Pending& p) noexcept {
      if (size_ == slots_.size()) return false;
      (*this)[size_++] = p;
      return true;
    }
    bool pushFront(const Pending& p) noexcept {
      if (size_ == slots_.size()) return false;
      head_ = (head_ + slots_.size() - 1) % slots_.size();
      ++size_;
      front() = p;
      return true;
    }
    void popFront(std::size_t n) noexcept {
      head_ = (head_ + n) % slots_.size();
      size_ -= n;
    }
    void clear() noexcept { head_ = size_ = 0; }

   private:
    std::vector<Pending> slots_;
    std::size_t head_ = 0, size_ = 0;
  };
  static constexpr std::size_t kErrorFrameRoom = 64;  ///< ring slots beyond hubQueueCapacity

  struct Batch;  // the preallocated recvmmsg / sendmmsg arrays of the hub thread (userspace_bus.cpp)
  void run();
  void drainClient(std::size_t slot, short& revents);
  void handleMessageLocked(int slot, const uint8_t* buf, ssize_t n,
                           std::chrono::steady_clock::time_point now);
  void enqueueErrorLocked(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC],
                          std::chrono::steady_clock::time_point now);
  void setBusOffLocked(bool bus_off, std::chrono::steady_clock::time_point now);
  bool dropDecisionLocked();
  void deliverDueLocked(std::chrono::steady_clock::time_point now);

  BusConfig cfg_;
  int listen_fd_ = -1;
  int wake_fd_[2] = {-1, -1};
  std::vector<int> clients_;
  mutable std::mutex mu_;
  PendingRing queue_;
  FaultConfig faults_;
  uint64_t rng_;
  uint64_t frame_counter_ = 0;
  bool bus_off_ = false;
  std::chrono::steady_clock::time_point bus_free_at_{};
  std::chrono::steady_clock::time_point last_delivery_{};
  HubStats stats_;
  std::unique_ptr<Batch> batch_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

/// One endpoint attached to a named user-space bus.
class UserSpaceBus final : public CanBus {
 public:
  /// Connects to the hub of cfg.name (starting an in-process hub first when cfg.startHub). Throws
  /// std::runtime_error naming the bus address when no hub answers.
  explicit UserSpaceBus(const BusConfig& cfg);
  ~UserSpaceBus() override;
  UserSpaceBus(const UserSpaceBus&) = delete;
  UserSpaceBus& operator=(const UserSpaceBus&) = delete;

  CanStatus send(const canfd_frame& frame, FrameFormat fmt) noexcept override;
  /// As n send() calls (same statuses and counters, same order on the medium), in one sendmmsg per
  /// kUserSpaceBatch frames: one hub wake-up for a cycle's frames instead of one per frame. Real-time
  /// safe: no allocation (preallocated arrays), never blocks, at most n + n / kUserSpaceBatch + 1 calls.
  std::size_t sendBatch(const TxFrame* frames, std::size_t n, CanStatus* status) noexcept override;
  /// One frame per call, read straight from the socket (no read-ahead: pollFd() stays readable exactly
  /// while receive() has a frame, which the callers that sleep on it rely on).
  CanStatus receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept override;
  int pollFd() const noexcept override { return fd_; }

  /// Fault injection from any attached process (e.g. a test or the drive emulator). Real-time safe.
  CanStatus sendHubControl(const HubControlMessage& msg) noexcept;
  /// The in-process hub when this endpoint started one, else nullptr.
  UserSpaceBusHub* hub() noexcept { return hub_.get(); }

 private:
  struct Batch;  // the preallocated sendmmsg arrays (userspace_bus.cpp)
  std::unique_ptr<UserSpaceBusHub> hub_;
  std::unique_ptr<Batch> batch_;
  int fd_ = -1;
  std::vector<can_filter> filters_;
  can_err_mask_t err_mask_;
};

}  // namespace toro::can
