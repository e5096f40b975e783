#pragma once
// In-process broadcast medium for unit tests and single-process emulation: endpoints attached to one
// MemoryBusMedium see each other's frames (never their own), with bounded queues. No bit timing (use
// UserSpaceBus for that). A mutex guards the queues, so send/receive are bounded but not lock-free.

#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "toro_can/can_bus.hpp"

namespace toro::can {

class MemoryBusMedium;

class MemoryBus final : public CanBus {
 public:
  CanStatus send(const canfd_frame& frame, FrameFormat fmt) noexcept override;
  CanStatus receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept override;
  void setFilters(std::vector<can_filter> filters, can_err_mask_t err_mask);
  std::size_t pending() const;

 private:
  friend class MemoryBusMedium;
  MemoryBus(std::shared_ptr<MemoryBusMedium> medium, std::size_t slot, std::string name,
            std::size_t capacity);
  std::shared_ptr<MemoryBusMedium> medium_;
  std::size_t slot_;
  std::vector<can_filter> filters_{{0U, 0U}};
  can_err_mask_t err_mask_ = CAN_ERR_MASK;
};

class MemoryBusMedium : public std::enable_shared_from_this<MemoryBusMedium> {
 public:
  static std::shared_ptr<MemoryBusMedium> create(std::size_t queue_capacity = 1024);
  /// Attach a new endpoint (start-up).
  std::unique_ptr<MemoryBus> attach(const std::string& name);
  /// Deliver an error frame to every endpoint.
  void injectErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC]);
  /// While bus-off, sends are refused and nothing is delivered.
  void setBusOff(bool bus_off);
  uint64_t framesOnBus() const;

 private:
  friend class MemoryBus;
  explicit MemoryBusMedium(std::size_t cap) : capacity_(cap) {}
  struct Queue {
    std::vector<RxFrame> ring;
    std::size_t head = 0, count = 0;
    uint64_t overflows = 0;
  };
  void pushLocked(std::size_t slot, const RxFrame& f);
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Queue> queues_;
  std::size_t capacity_;
  bool bus_off_ = false;
  uint64_t frames_on_bus_ = 0;
};

}  // namespace toro::can
