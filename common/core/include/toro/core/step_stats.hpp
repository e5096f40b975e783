#pragma once
// Per-tick compute-time statistics (p50/p99/max) over a fixed window, for the health topic and summaries.
#include <array>
#include <cstddef>
#include <cstdint>

namespace toro {

class StepStats {
 public:
  static constexpr std::size_t kWindow = 4096;
  struct Summary {
    double p50_us = 0.0;
    double p99_us = 0.0;
    double max_us = 0.0;
    std::uint64_t count = 0;  // samples ever recorded
  };

  /// Records one duration. Real-time safe: O(1), no allocation.
  void record(std::int64_t duration_ns) noexcept;
  /// Percentiles over the last kWindow records. O(kWindow); call at the health rate, not per tick.
  Summary summarize() noexcept;
  /// Maximum over everything recorded so far [us].
  double maxEverUs() const noexcept { return static_cast<double>(max_ever_ns_) * 1e-3; }

 private:
  std::array<std::int64_t, kWindow> ring_{};
  std::array<std::int64_t, kWindow> scratch_{};
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t max_ever_ns_ = 0;
};

}  // namespace toro
