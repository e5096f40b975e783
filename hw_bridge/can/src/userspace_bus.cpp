#include "toro_can/userspace_bus.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <stdexcept>

namespace toro::can {

namespace {

using Clock = std::chrono::steady_clock;

std::string errnoText(int e) {
  return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")";
}

// Builds the AF_UNIX address; returns its length. Abstract namespace when runDir is empty.
socklen_t makeAddress(const std::string& bus_name, const std::string& run_dir, sockaddr_un& addr) {
  std::memset(&addr, 0, sizeof(addr));
  addr.sun_family = AF_UNIX;
  std::string path;
  if (run_dir.empty()) {
    path = std::string(1, '\0') + "toro_can/" + bus_name;
  } else {
    path = run_dir + "/" + bus_name + ".canbus";
  }
  if (path.size() >= sizeof(addr.sun_path))
    throw std::runtime_error("user-space CAN bus '" + bus_name + "': socket path too long: " + run_dir);
  std::memcpy(addr.sun_path, path.data(), path.size());
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size() + (run_dir.empty() ? 0 : 1));
}

// A frame waits in the sender's socket buffer until the receiver reads it (AF_UNIX charges the
// sender). The default buffer (~212 kB) holds ~278 frames: 9 ticks of the master's 32 frames, less
// than a hub thread starved on a loaded 2-core machine can miss, and then send() fails
// (WouldBlock, "send failed" in the master). 1 MB (the kernel doubles it) holds ~2700 frames.
// Best effort: SO_SNDBUFFORCE where permitted, else SO_SNDBUF up to net.core.wmem_max.
void enlargeSendBuffer(int fd) {
  const int bytes = kUserSpaceSendBufferBytes;
  if (::setsockopt(fd, SOL_SOCKET, SO_SNDBUFFORCE, &bytes, sizeof bytes) != 0)
    ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
}

timespec toTimespec(std::chrono::nanoseconds d) {
  const auto ns = d.count() < 0 ? 0 : d.count();
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}

}  // namespace

// The hub thread's arrays: one endpoint's messages read with one recvmmsg, the due frames handed to one
// receiver with one sendmmsg. Allocated with the hub (start-up), used only by its thread.
struct UserSpaceBusHub::Batch {
  alignas(8) uint8_t rx[kUserSpaceBatch][CANFD_MTU + 8];
  iovec rxIov[kUserSpaceBatch];
  mmsghdr rxMsg[kUserSpaceBatch];
  iovec txIov[kUserSpaceBatch];
  mmsghdr txMsg[kUserSpaceBatch];
  Batch() {
    std::memset(rxMsg, 0, sizeof(rxMsg));
    std::memset(txMsg, 0, sizeof(txMsg));
    for (std::size_t i = 0; i < kUserSpaceBatch; ++i) {
      rxIov[i] = iovec{rx[i], sizeof(rx[i])};
      rxMsg[i].msg_hdr.msg_iov = &rxIov[i];
      rxMsg[i].msg_hdr.msg_iovlen = 1;
      txMsg[i].msg_hdr.msg_iov = &txIov[i];
      txMsg[i].msg_hdr.msg_iovlen = 1;
    }
  }
};

// An endpoint's sendBatch() arrays (allocated with the endpoint).
struct UserSpaceBus::Batch {
  iovec iov[kUserSpaceBatch];
  mmsghdr msg[kUserSpaceBatch];
  std::size_t index[kUserSpaceBatch];  // frames[] index of each message
  Batch() {
    std::memset(msg, 0, sizeof(msg));
    for (std::size_t i = 0; i < kUserSpaceBatch; ++i) {
      msg[i].msg_hdr.msg_iov = &iov[i];
      msg[i].msg_hdr.msg_iovlen = 1;
    }
  }
};

std::string hubAddressDescription(const std::string& bus_name, const std::string& run_dir) {
  if (run_dir.empty()) return "@toro_can/" + bus_name + " (abstract AF_UNIX socket)";
  return run_dir + "/" + bus_name + ".canbus";
}

// ------------------------------------------------------------------------------------------------ hub

UserSpaceBusHub::UserSpaceBusHub(const BusConfig& cfg)
    : cfg_(cfg),
      queue_(cfg.hubQueueCapacity + kErrorFrameRoom),
      faults_(cfg.faults),
      rng_(cfg.faults.seed),
      batch_(std::make_unique<Batch>()) {
  const std::string who =
      "user-space CAN hub '" + cfg.name + "' at " + hubAddressDescription(cfg.name, cfg.runDir);
  sockaddr_un addr;
  const socklen_t len = makeAddress(cfg.name, cfg.runDir, addr);
  listen_fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw std::runtime_error(who + ": socket failed: " + errnoText(errno));
  if (!cfg.runDir.empty()) ::unlink(addr.sun_path);  // stale socket from a crashed hub
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0 || ::listen(listen_fd_, 16) != 0) {
    const int e = errno;
    ::close(listen_fd_);
    throw std::runtime_error(who + ": bind/listen failed: " + errnoText(e) +
                             (e == EADDRINUSE ? " - another hub already serves this bus" : ""));
  }
  if (::pipe2(wake_fd_, O_NONBLOCK | O_CLOEXEC) != 0) {
    ::close(listen_fd_);
    throw std::runtime_error(who + ": pipe failed: " + errnoText(errno));
  }
  if (rng_ == 0) rng_ = 0x9E3779B97F4A7C15ULL;
}

UserSpaceBusHub::~UserSpaceBusHub() {
  stop();
  for (int c : clients_)
    if (c >= 0) ::close(c);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (wake_fd_[0] >= 0) ::close(wake_fd_[0]);
  if (wake_fd_[1] >= 0) ::close(wake_fd_[1]);
  if (!cfg_.runDir.empty()) ::unlink((cfg_.runDir + "/" + cfg_.name + ".canbus").c_str());
}

void UserSpaceBusHub::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void UserSpaceBusHub::stop() {
  if (!running_.exchange(false)) return;
  const char b = 1;
  [[maybe_unused]] ssize_t w = ::write(wake_fd_[1], &b, 1);
  if (thread_.joinable()) thread_.join();
}

HubStats UserSpaceBusHub::stats() const {
  std::lock_guard lk(mu_);
  HubStats s = stats_;
  s.clients = 0;
  for (int c : clients_)
    if (c >= 0) ++s.clients;
  return s;
}

void UserSpaceBusHub::setFaults(const FaultConfig& f) {
  std::lock_guard lk(mu_);
  faults_ = f;
  rng_ = f.seed ? f.seed : 0x9E3779B97F4A7C15ULL;
}

void UserSpaceBusHub::injectErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC]) {
  {
    std::lock_guard lk(mu_);
    enqueueErrorLocked(error_class, data, Clock::now());
  }
  const char b = 0;
  [[maybe_unused]] ssize_t w = ::write(wake_fd_[1], &b, 1);
}

void UserSpaceBusHub::setBusOff(bool bus_off) {
  {
    std::lock_guard lk(mu_);
    setBusOffLocked(bus_off, Clock::now());
  }
  const char b = 0;
  [[maybe_unused]] ssize_t w = ::write(wake_fd_[1], &b, 1);
}

void UserSpaceBusHub::enqueueErrorLocked(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC],
                                         Clock::time_point now) {
  Pending p;
  makeErrorFrame(error_class, data, p.frame);
  p.size = CAN_MTU;
  p.sender = -1;
  p.deliverAt = now;  // error signalling is immediate, it does not wait for the bus slot
  if (!queue_.pushFront(p)) ++stats_.queueOverflows;
}

void UserSpaceBusHub::setBusOffLocked(bool bus_off, Clock::time_point now) {
  if (bus_off == bus_off_) return;
  bus_off_ = bus_off;
  const uint8_t none[CAN_ERR_DLC] = {};
  if (bus_off) {
    // Frames not yet on the wire are lost with the controller.
    queue_.clear();
    enqueueErrorLocked(CAN_ERR_BUSOFF, none, now);
  } else {
    bus_free_at_ = now;
    enqueueErrorLocked(CAN_ERR_RESTARTED, none, now);
  }
}

bool UserSpaceBusHub::dropDecisionLocked() {
  ++frame_counter_;
  if (faults_.dropEveryNth != 0 && frame_counter_ % faults_.dropEveryNth == 0) return true;
  if (faults_.dropProbability > 0.0) {
    // xorshift64*: deterministic for a given seed and frame sequence.
    rng_ ^= rng_ >> 12;
    rng_ ^= rng_ << 25;
    rng_ ^= rng_ >> 27;
    const uint64_t r = rng_ * 0x2545F4914F6CDD1DULL;
    const double u = static_cast<double>(r >> 11) * (1.0 / 9007199254740992.0);
    if (u < faults_.dropProbability) return true;
  }
  return false;
}

void UserSpaceBusHub::handleMessageLocked(int slot, const uint8_t* buf, ssize_t n, Clock::time_point now) {
  if (n == static_cast<ssize_t>(sizeof(HubControlMessage))) {
    HubControlMessage m;
    std::memcpy(&m, buf, sizeof(m));
    if (m.magic != HubControlMessage::kMagic) {
      ++stats_.malformed;
      return;
    }
    switch (m.op) {
      case HubControlMessage::kSetBusOff:
        setBusOffLocked(m.arg != 0, now);
        break;
      case HubControlMessage::kInjectError:
        enqueueErrorLocked(m.arg, m.data, now);
        break;
      case HubControlMessage::kSetDropEveryNth:
        faults_.dropEveryNth = m.arg;
        break;
      case HubControlMessage::kSetDropProbabilityPpm:
        faults_.dropProbability = m.arg * 1e-6;
        break;
      default:
        ++stats_.malformed;
    }
    return;
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
    ++stats_.malformed;
    return;
  }
  Pending p;
  std::memset(&p.frame, 0, sizeof(p.frame));
  std::memcpy(&p.frame, buf, static_cast<std::size_t>(n));
  p.size = static_cast<uint8_t>(n);
  p.sender = slot;
  const FrameFormat fmt = n == static_cast<ssize_t>(CANFD_MTU) ? FrameFormat::kFd : FrameFormat::kClassic;
  if (validateTxFrame(p.frame, fmt) != CanStatus::kOk) {
    ++stats_.malformed;
    return;
  }
  if (bus_off_) {
    ++stats_.framesRefusedBusOff;
    return;
  }
  const FrameBits bits = frameBits(p.frame, fmt);
  const auto dur = frameDuration(bits, cfg_.nominalBitrate, cfg_.dataBitrate);
  if (bus_free_at_ < now) bus_free_at_ = now;
  bus_free_at_ += dur;
  ++stats_.framesOnBus;
  stats_.nominalBits += bits.nominalBits;
  stats_.dataBits += bits.dataBits;
  stats_.busyTime += dur;
  if (dropDecisionLocked()) {
    ++stats_.framesDropped;
    return;
  }
  if (queue_.size() >= cfg_.hubQueueCapacity) {
    ++stats_.queueOverflows;
    return;
  }
  p.deliverAt = bus_free_at_ + faults_.extraDelay;
  queue_.pushBack(p);  // room checked above
  if (queue_.size() > stats_.maxQueueDepth) stats_.maxQueueDepth = queue_.size();
}

// Every frame that is due goes to each receiver in one sendmmsg (kUserSpaceBatch at a time), in queue
// order. A receiver that refuses a message (socket full, gone) costs one more call for the messages
// behind it, each tried once as before: per-receiver deliveries and overflows are counted per frame.
// Bounded: the due frames (at most the queue capacity) times the receivers.
void UserSpaceBusHub::deliverDueLocked(Clock::time_point now) {
  // At most one delivery per quantum, also when the hub woke for an incoming frame.
  if (cfg_.deliveryQuantum.count() > 0 && now < last_delivery_ + cfg_.deliveryQuantum) return;
  if (!queue_.empty() && queue_.front().deliverAt <= now) last_delivery_ = now;
  Batch& bt = *batch_;
  while (!queue_.empty() && queue_.front().deliverAt <= now) {
    std::size_t due = 1;
    while (due < kUserSpaceBatch && due < queue_.size() && queue_[due].deliverAt <= now) ++due;
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      if (clients_[i] < 0) continue;
      unsigned int m = 0;
      for (std::size_t k = 0; k < due; ++k) {
        Pending& p = queue_[k];
        if (static_cast<int>(i) == p.sender) continue;  // never back to the sender
        bt.txIov[m] = iovec{&p.frame, p.size};
        ++m;
      }
      unsigned int done = 0;
      while (done < m) {
        const int r = ::sendmmsg(clients_[i], bt.txMsg + done, m - done, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (r <= 0) {  // the first message left was refused; the ones behind it are tried again
          ++stats_.deliveryOverflows;
          ++done;
          continue;
        }
        for (int k = 0; k < r; ++k) {
          if (bt.txMsg[done + k].msg_len == bt.txIov[done + k].iov_len)
            ++stats_.framesDelivered;
          else
            ++stats_.deliveryOverflows;
        }
        done += static_cast<unsigned int>(r);
      }
    }
    queue_.popFront(due);
  }
}

// Reads what endpoint `slot` has sent, in order, kUserSpaceBatch messages per recvmmsg (each message is
// one frame: SOCK_SEQPACKET keeps boundaries), at most 256 per wake-up as before; end of file sets
// POLLHUP in `revents`.
void UserSpaceBusHub::drainClient(std::size_t slot, short& revents) {
  Batch& bt = *batch_;
  const int fd = clients_[slot];
  for (std::size_t total = 0; total < 256;) {
    const int got = ::recvmmsg(fd, bt.rxMsg, kUserSpaceBatch, MSG_DONTWAIT, nullptr);
    if (got <= 0) {
      if (got == 0) revents |= POLLHUP;
      return;
    }
    const auto now = Clock::now();
    std::lock_guard lk(mu_);
    for (int k = 0; k < got; ++k) {
      const ssize_t n = static_cast<ssize_t>(bt.rxMsg[k].msg_len);
      if (n == 0) {  // end of file: the endpoint closed (recvmmsg fills the rest with empty reads)
        revents |= POLLHUP;
        return;
      }
      handleMessageLocked(static_cast<int>(slot), bt.rx[k], n, now);
    }
    total += static_cast<std::size_t>(got);
    if (static_cast<std::size_t>(got) < kUserSpaceBatch) return;  // drained
  }
}

void UserSpaceBusHub::run() {
  std::vector<pollfd> fds;
  while (running_.load()) {
    fds.clear();
    fds.push_back({wake_fd_[0], POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    for (int c : clients_) fds.push_back({c, static_cast<short>(c >= 0 ? POLLIN : 0), 0});
    timespec ts = toTimespec(std::chrono::milliseconds(100));
    {
      std::lock_guard lk(mu_);
      if (!queue_.empty()) {
        auto wake = queue_.front().deliverAt;
        if (cfg_.deliveryQuantum.count() > 0) wake = std::max(wake, last_delivery_ + cfg_.deliveryQuantum);
        ts = toTimespec(wake - Clock::now());
      }
    }
    const int r = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
    if (r < 0 && errno != EINTR) break;
    if (fds[0].revents & POLLIN) {
      char tmp[64];
      while (::read(wake_fd_[0], tmp, sizeof(tmp)) > 0) {
      }
    }
    if (fds[1].revents & POLLIN) {
      for (;;) {
        const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (c < 0) break;
        enlargeSendBuffer(c);  // deliveries to a receiver that is briefly not reading
        std::lock_guard lk(mu_);
        bool placed = false;
        for (int& slot : clients_)
          if (slot < 0) {
            slot = c;
            placed = true;
            break;
          }
        if (!placed) clients_.push_back(c);
      }
    }
    for (std::size_t i = 2; i < fds.size(); ++i) {
      const std::size_t slot = i - 2;
      if (fds[i].fd < 0) continue;
      if (fds[i].revents & POLLIN) drainClient(slot, fds[i].revents);
      if (fds[i].revents & (POLLHUP | POLLERR)) {
        std::lock_guard lk(mu_);
        ::close(clients_[slot]);
        clients_[slot] = -1;
      }
    }
    std::lock_guard lk(mu_);
    deliverDueLocked(Clock::now());
  }
}

// ------------------------------------------------------------------------------------------- endpoint

UserSpaceBus::UserSpaceBus(const BusConfig& cfg)
    : CanBus(cfg.name), batch_(std::make_unique<Batch>()), filters_(cfg.filters), err_mask_(cfg.errorMask) {
  if (cfg.startHub) {
    hub_ = std::make_unique<UserSpaceBusHub>(cfg);
    hub_->start();
  }
  sockaddr_un addr;
  const socklen_t len = makeAddress(cfg.name, cfg.runDir, addr);
  fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0)
    throw std::runtime_error("user-space CAN bus '" + cfg.name + "': socket failed: " + errnoText(errno));
  enlargeSendBuffer(fd_);
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(
        "user-space CAN bus '" + cfg.name + "': no hub at " + hubAddressDescription(cfg.name, cfg.runDir) +
        ": connect failed: " + errnoText(e) + " - start one (startHub / toro_can_hub) before attaching");
  }
}

UserSpaceBus::~UserSpaceBus() {
  if (fd_ >= 0) ::close(fd_);
  hub_.reset();
}

namespace {
CanStatus sendErrorStatus(int e, BusCounters& counters) noexcept {
  if (e == EAGAIN || e == EWOULDBLOCK) {
    ++counters.txWouldBlock;
    return CanStatus::kWouldBlock;
  }
  if (e == EPIPE || e == ECONNRESET) return CanStatus::kClosed;
  return CanStatus::kIoError;
}
}  // namespace

CanStatus UserSpaceBus::send(const canfd_frame& frame, FrameFormat fmt) noexcept {
  if (const CanStatus s = admitTx(frame, fmt); s != CanStatus::kOk) return s;
  const std::size_t size = fmt == FrameFormat::kFd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::send(fd_, &frame, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.txFrames;
    return CanStatus::kOk;
  }
  if (n < 0) return sendErrorStatus(errno, counters_);
  return CanStatus::kIoError;
}

std::size_t UserSpaceBus::sendBatch(const TxFrame* frames, std::size_t n, CanStatus* status) noexcept {
  Batch& bt = *batch_;
  std::size_t ok = 0;
  for (std::size_t first = 0; first < n;) {
    // The next kUserSpaceBatch frames: the refused ones get their status, the others one message each.
    const std::size_t end = first + std::min(kUserSpaceBatch, n - first);
    unsigned int m = 0;
    for (std::size_t i = first; i < end; ++i) {
      status[i] = admitTx(frames[i].frame, frames[i].format);
      if (status[i] != CanStatus::kOk) continue;
      const std::size_t size = frames[i].format == FrameFormat::kFd ? CANFD_MTU : CAN_MTU;
      bt.iov[m] = iovec{const_cast<canfd_frame*>(&frames[i].frame), size};  // sendmmsg only reads it
      bt.index[m] = i;
      ++m;
    }
    unsigned int done = 0;
    while (done < m) {
      const int r = ::sendmmsg(fd_, bt.msg + done, m - done, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (r <= 0) {  // the first message left failed (its errno); the ones behind it are tried again
        status[bt.index[done]] = sendErrorStatus(errno, counters_);
        ++done;
        continue;
      }
      for (int k = 0; k < r; ++k) {
        const std::size_t i = bt.index[done + k];
        if (bt.msg[done + k].msg_len == bt.iov[done + k].iov_len) {
          status[i] = CanStatus::kOk;
          ++counters_.txFrames;
          ++ok;
        } else {
          status[i] = CanStatus::kIoError;
        }
      }
      done += static_cast<unsigned int>(r);
    }
    first = end;
  }
  return ok;
}

CanStatus UserSpaceBus::sendHubControl(const HubControlMessage& msg) noexcept {
  const ssize_t n = ::send(fd_, &msg, sizeof(msg), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof(msg))) return CanStatus::kOk;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return CanStatus::kWouldBlock;
  return CanStatus::kIoError;
}

CanStatus UserSpaceBus::receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = Clock::now() + timeout;
  alignas(8) uint8_t buf[CANFD_MTU + 8];
  for (int guard = 0; guard < 256; ++guard) {  // bounded number of skipped messages per call
    const ssize_t n = ::recv(fd_, buf, sizeof(buf), MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(CAN_MTU) || n == static_cast<ssize_t>(CANFD_MTU)) {
      std::memset(&out.frame, 0, sizeof(out.frame));
      std::memcpy(&out.frame, buf, static_cast<std::size_t>(n));
      out.format = n == static_cast<ssize_t>(CANFD_MTU) ? FrameFormat::kFd : FrameFormat::kClassic;
      out.stamp = Clock::now();
      if (admitRx(out, filters_, err_mask_)) return CanStatus::kOk;
      continue;
    }
    if (n == 0) return CanStatus::kClosed;
    if (n > 0) {
      ++counters_.rxMalformed;
      continue;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return CanStatus::kIoError;
    const auto now = Clock::now();
    if (now >= deadline) return CanStatus::kTimeout;
    const timespec ts = toTimespec(deadline - now);
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r == 0) return CanStatus::kTimeout;
    if (r < 0 && errno != EINTR) return CanStatus::kIoError;
    if (r > 0 && (p.revents & (POLLHUP | POLLERR)) && !(p.revents & POLLIN)) return CanStatus::kClosed;
  }
  return CanStatus::kTimeout;
}

}  // namespace toro::can
