#pragma once
// SocketCAN raw socket bus (CAN_RAW with CAN_RAW_FD_FRAMES, filters and error mask, non-blocking).

#include "toro_can/can_bus.hpp"

namespace toro::can {

class SocketCanBus final : public CanBus {
 public:
  /// Opens and binds a CAN_RAW socket on interface cfg.name. Throws std::runtime_error with a clear
  /// message when the kernel has no AF_CAN support (EAFNOSUPPORT), the interface does not exist, or a
  /// socket option is refused.
  explicit SocketCanBus(const BusConfig& cfg);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  CanStatus send(const canfd_frame& frame, FrameFormat fmt) noexcept override;
  CanStatus receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept override;
  int pollFd() const noexcept override { return fd_; }

  /// True when this kernel can create AF_CAN sockets (tests use it to skip).
  static bool kernelSupportsCan(std::string* why_not = nullptr);

 private:
  int fd_ = -1;
  std::vector<can_filter> filters_;
  can_err_mask_t err_mask_;
};

}  // namespace toro::can
