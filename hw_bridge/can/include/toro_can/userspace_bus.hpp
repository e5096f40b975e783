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

#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "toro_can/can_bus.hpp"

namespace toro::can {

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
  uint64_t queueOverflows = 0;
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
  void run();
  void handleMessage(int slot, const uint8_t* buf, ssize_t n, std::chrono::steady_clock::time_point now);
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
  std::deque<Pending> queue_;
  FaultConfig faults_;
  uint64_t rng_;
  uint64_t frame_counter_ = 0;
  bool bus_off_ = false;
  std::chrono::steady_clock::time_point bus_free_at_{};
  std::chrono::steady_clock::time_point last_delivery_{};
  HubStats stats_;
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
  CanStatus receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept override;
  int pollFd() const noexcept override { return fd_; }

  /// Fault injection from any attached process (e.g. a test or the drive emulator). Real-time safe.
  CanStatus sendHubControl(const HubControlMessage& msg) noexcept;
  /// The in-process hub when this endpoint started one, else nullptr.
  UserSpaceBusHub* hub() noexcept { return hub_.get(); }

 private:
  std::unique_ptr<UserSpaceBusHub> hub_;
  int fd_ = -1;
  std::vector<can_filter> filters_;
  can_err_mask_t err_mask_;
};

}  // namespace toro::can
