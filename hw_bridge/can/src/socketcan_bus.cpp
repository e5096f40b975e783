#include "toro_can/socketcan_bus.hpp"

#include <fcntl.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace toro::can {

namespace {
std::string errnoText(int e) {
  return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")";
}
}  // namespace

bool SocketCanBus::kernelSupportsCan(std::string* why_not) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (why_not) *why_not = "socket(AF_CAN, SOCK_RAW, CAN_RAW) failed: " + errnoText(errno);
    return false;
  }
  ::close(fd);
  return true;
}

SocketCanBus::SocketCanBus(const BusConfig& cfg)
    : CanBus(cfg.name), filters_(cfg.filters), err_mask_(cfg.errorMask) {
  const std::string who = "SocketCAN bus '" + cfg.name + "': ";
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    std::string hint;
    if (e == EAFNOSUPPORT)
      hint =
          " - this kernel has no CAN support (no can/can_raw module); use the user-space bus "
          "(transport: userspace)";
    throw std::runtime_error(who + "socket(AF_CAN, SOCK_RAW, CAN_RAW) failed: " + errnoText(e) + hint);
  }
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(who + what + " failed: " + errnoText(e));
  };
  const int on = 1;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0)
    fail("setsockopt(CAN_RAW_FD_FRAMES) (interface or kernel without CAN FD?)");
  if (filters_.size() > CAN_RAW_FILTER_MAX) {
    errno = EINVAL;
    fail("more than CAN_RAW_FILTER_MAX filters");
  }
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters_.empty() ? nullptr : filters_.data(),
                   static_cast<socklen_t>(filters_.size() * sizeof(can_filter))) != 0)
    fail("setsockopt(CAN_RAW_FILTER)");
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask_, sizeof(err_mask_)) != 0)
    fail("setsockopt(CAN_RAW_ERR_FILTER)");
  const unsigned ifindex = ::if_nametoindex(cfg.name.c_str());
  if (ifindex == 0) fail("if_nametoindex('" + cfg.name + "')");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) fail("bind");
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

CanStatus SocketCanBus::send(const canfd_frame& frame, FrameFormat fmt) noexcept {
  if (const CanStatus s = admitTx(frame, fmt); s != CanStatus::kOk) return s;
  const std::size_t size = fmt == FrameFormat::kFd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::send(fd_, &frame, size, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.txFrames;
    return CanStatus::kOk;
  }
  if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) {
    ++counters_.txWouldBlock;
    return CanStatus::kWouldBlock;
  }
  if (n < 0 && errno == ENETDOWN) return CanStatus::kBusOff;
  return CanStatus::kIoError;
}

CanStatus SocketCanBus::receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // Bounded: at most this many filtered/malformed messages are skipped per call.
  for (int guard = 0; guard < 256; ++guard) {
    const ssize_t n = ::recv(fd_, &out.frame, sizeof(out.frame), MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(CAN_MTU) || n == static_cast<ssize_t>(CANFD_MTU)) {
      out.format = n == static_cast<ssize_t>(CANFD_MTU) ? FrameFormat::kFd : FrameFormat::kClassic;
      out.stamp = std::chrono::steady_clock::now();
      if (admitRx(out, filters_, err_mask_)) return CanStatus::kOk;
      continue;  // filtering happens in the kernel; this only catches error frames we decode
    }
    if (n >= 0) {
      ++counters_.rxMalformed;
      continue;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return CanStatus::kIoError;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return CanStatus::kTimeout;
    const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count();
    const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r == 0) return CanStatus::kTimeout;
    if (r < 0 && errno != EINTR) return CanStatus::kIoError;
  }
  return CanStatus::kTimeout;
}

}  // namespace toro::can
