#include "toro/core/step_stats.hpp"

#include <algorithm>
#include <limits>

#include "toro/core/time.hpp"

namespace toro {

void StepStats::record(std::int64_t duration_ns, std::int64_t cpu_ns) noexcept {
  ring_[next_] = duration_ns;
  next_ = (next_ + 1) % kWindow;
  ++count_;
  max_ever_ns_ = std::max(max_ever_ns_, duration_ns);
  total_ns_ += duration_ns;
  if (cpu_ns >= 0) {
    total_cpu_ns_ += std::max<std::int64_t>(0, cpu_ns - cpu_clock_overhead_ns_);
    ++cpu_count_;
  }
}

StepStats::Summary StepStats::summarize() noexcept {
  Summary s;
  s.count = count_;
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(count_, kWindow));
  if (n == 0) return s;
  std::copy_n(ring_.begin(), n, scratch_.begin());
  auto at = [&](double q) {
    const std::size_t k = std::min(n - 1, static_cast<std::size_t>(q * static_cast<double>(n - 1) + 0.5));
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(k),
                     scratch_.begin() + static_cast<std::ptrdiff_t>(n));
    return static_cast<double>(scratch_[k]) * 1e-3;
  };
  s.p50_us = at(0.50);
  s.p99_us = at(0.99);
  s.max_us = static_cast<double>(
                 *std::max_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(n))) *
             1e-3;
  return s;
}

std::int64_t measureThreadCpuClockOverheadNs() noexcept {
  std::int64_t best = std::numeric_limits<std::int64_t>::max();
  for (int i = 0; i < 64; ++i) {
    const std::int64_t a = threadCpuNs();
    best = std::min(best, threadCpuNs() - a);
  }
  return best;
}

}  // namespace toro
