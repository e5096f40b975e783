#pragma once
// A fixed-capacity FIFO: no allocation after construction, for per-tick bookkeeping.
#include <array>
#include <cstddef>

namespace toro {

template <class T, std::size_t N>
class Ring {
 public:
  bool empty() const noexcept { return size_ == 0; }
  std::size_t size() const noexcept { return size_; }
  T& front() noexcept { return items_[head_]; }
  const T& at(std::size_t i) const noexcept { return items_[(head_ + i) % N]; }
  /// Precondition: !empty().
  void pop() noexcept {
    head_ = (head_ + 1) % N;
    --size_;
  }
  /// Appends `t`; when full, the oldest item is dropped first (returns true then).
  bool push(const T& t) noexcept {
    bool dropped = false;
    if (size_ == N) {
      pop();
      dropped = true;
    }
    items_[(head_ + size_) % N] = t;
    ++size_;
    return dropped;
  }

 private:
  std::array<T, N> items_{};
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace toro
