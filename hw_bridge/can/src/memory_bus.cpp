#include "toro_can/memory_bus.hpp"

namespace toro::can {

std::shared_ptr<MemoryBusMedium> MemoryBusMedium::create(std::size_t queue_capacity) {
  return std::shared_ptr<MemoryBusMedium>(new MemoryBusMedium(queue_capacity));
}

std::unique_ptr<MemoryBus> MemoryBusMedium::attach(const std::string& name) {
  std::lock_guard lk(mu_);
  queues_.push_back(Queue{});
  queues_.back().ring.resize(capacity_);
  return std::unique_ptr<MemoryBus>(new MemoryBus(shared_from_this(), queues_.size() - 1, name, capacity_));
}

void MemoryBusMedium::pushLocked(std::size_t slot, const RxFrame& f) {
  Queue& q = queues_[slot];
  if (q.count == q.ring.size()) {
    ++q.overflows;
    return;
  }
  q.ring[(q.head + q.count) % q.ring.size()] = f;
  ++q.count;
}

void MemoryBusMedium::injectErrorFrame(uint32_t error_class, const uint8_t (&data)[CAN_ERR_DLC]) {
  RxFrame f;
  makeErrorFrame(error_class, data, f.frame);
  f.format = FrameFormat::kClassic;
  {
    std::lock_guard lk(mu_);
    for (std::size_t i = 0; i < queues_.size(); ++i) pushLocked(i, f);
  }
  cv_.notify_all();
}

void MemoryBusMedium::setBusOff(bool bus_off) {
  const uint8_t none[CAN_ERR_DLC] = {};
  {
    std::lock_guard lk(mu_);
    if (bus_off_ == bus_off) return;
    bus_off_ = bus_off;
  }
  injectErrorFrame(bus_off ? CAN_ERR_BUSOFF : CAN_ERR_RESTARTED, none);
}

uint64_t MemoryBusMedium::framesOnBus() const {
  std::lock_guard lk(mu_);
  return frames_on_bus_;
}

MemoryBus::MemoryBus(std::shared_ptr<MemoryBusMedium> medium, std::size_t slot, std::string name, std::size_t)
    : CanBus(std::move(name)), medium_(std::move(medium)), slot_(slot) {}

void MemoryBus::setFilters(std::vector<can_filter> filters, can_err_mask_t err_mask) {
  filters_ = std::move(filters);
  err_mask_ = err_mask;
}

std::size_t MemoryBus::pending() const {
  std::lock_guard lk(medium_->mu_);
  return medium_->queues_[slot_].count;
}

CanStatus MemoryBus::send(const canfd_frame& frame, FrameFormat fmt) noexcept {
  if (const CanStatus s = admitTx(frame, fmt); s != CanStatus::kOk) return s;
  RxFrame f;
  f.frame = frame;
  f.format = fmt;
  {
    std::lock_guard lk(medium_->mu_);
    if (medium_->bus_off_) {
      ++counters_.txRejected;
      return CanStatus::kBusOff;
    }
    ++medium_->frames_on_bus_;
    for (std::size_t i = 0; i < medium_->queues_.size(); ++i)
      if (i != slot_) medium_->pushLocked(i, f);
  }
  medium_->cv_.notify_all();
  ++counters_.txFrames;
  return CanStatus::kOk;
}

CanStatus MemoryBus::receive(RxFrame& out, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::unique_lock lk(medium_->mu_);
  for (int guard = 0; guard < 4096; ++guard) {
    auto& q = medium_->queues_[slot_];
    if (q.count == 0) {
      if (timeout.count() <= 0) return CanStatus::kTimeout;
      if (!medium_->cv_.wait_until(lk, deadline, [&] { return q.count > 0; })) return CanStatus::kTimeout;
    }
    out = q.ring[q.head];
    q.head = (q.head + 1) % q.ring.size();
    --q.count;
    out.stamp = std::chrono::steady_clock::now();
    if (admitRx(out, filters_, err_mask_)) return CanStatus::kOk;
  }
  return CanStatus::kTimeout;
}

}  // namespace toro::can
