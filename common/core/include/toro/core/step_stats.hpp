#pragma once
// Per-tick compute-time statistics (p50/p99/max) over a fixed window, for the health topic and summaries.
#include <array>
#include <cstddef>
#include <cstdint>

#include "toro/core/time.hpp"

namespace toro {

class StepStats {
 public:
  static constexpr std::size_t kWindow = 4096;
  /// One step in this many carries its CPU time (cpuSampleDue): the thread's CPU clock is a system call
  /// (~1.3 us on the 2-core VM, two per timed step), which on every step of every process was measurement
  /// overhead on the tick path. The steps' CPU per tick is the sampled steps' mean CPU time times the steps
  /// (HealthPublisher::cpuPerTick, from totalCpuNs/cpuCount/count). Odd, so that it does not alias with
  /// work done every 2nd, 4th or 10th step.
  static constexpr std::uint64_t kCpuSampleEvery = 7;
  struct Summary {
    double p50_us = 0.0;
    double p99_us = 0.0;
    double max_us = 0.0;
    std::uint64_t count = 0;  // samples ever recorded
  };

  /// Whether the step about to be recorded should carry its CPU time (one in kCpuSampleEvery, the first
  /// included). Real-time safe.
  bool cpuSampleDue() const noexcept { return count_ % kCpuSampleEvery == 0; }
  /// At a step's start: the thread's CPU clock if the step is to carry its CPU time (cpuSampleDue),
  /// else -1. Hand it to cpuSince() at the step's end. Real-time safe.
  std::int64_t cpuStart() const noexcept { return cpuSampleDue() ? threadCpuNs() : -1; }
  /// The CPU time since `start` (cpuStart()), -1 for a step that is not sampled. Real-time safe.
  static std::int64_t cpuSince(std::int64_t start) noexcept { return start < 0 ? -1 : threadCpuNs() - start; }
  /// Records one duration (wall clock) and, if known (>= 0), the CPU time the step's thread spent in it,
  /// less the clock-read overhead (setCpuClockOverheadNs; not below 0). Real-time safe: O(1), no
  /// allocation.
  void record(std::int64_t duration_ns, std::int64_t cpu_ns = -1) noexcept;
  /// What a CPU time read around a step holds besides the step [ns] (measureThreadCpuClockOverheadNs):
  /// subtracted from every recorded CPU time. 0 until set.
  void setCpuClockOverheadNs(std::int64_t ns) noexcept { cpu_clock_overhead_ns_ = ns > 0 ? ns : 0; }
  /// Percentiles over the last kWindow records. O(kWindow); call at the health rate, not per tick.
  Summary summarize() noexcept;
  /// Maximum over everything recorded so far [us].
  double maxEverUs() const noexcept { return static_cast<double>(max_ever_ns_) * 1e-3; }
  /// Sum of every duration recorded so far [ns]: differences of it over a window give the mean step time
  /// there (a mean adds up over ticks; the p50 of a skewed distribution does not).
  std::int64_t totalNs() const noexcept { return total_ns_; }
  /// Sum of the CPU times recorded so far [ns] (of the records that carried one, see kCpuSampleEvery):
  /// differences of it over a window divided by those of cpuCount() are the mean CPU time of a step
  /// there; times count() per tick, what the steps cost; a process's CPU per tick minus that is what a
  /// tick costs it around its step.
  std::int64_t totalCpuNs() const noexcept { return total_cpu_ns_; }
  /// Records that carried a CPU time.
  std::uint64_t cpuCount() const noexcept { return cpu_count_; }
  /// Records so far (steps), with or without a CPU time.
  std::uint64_t count() const noexcept { return count_; }

 private:
  std::array<std::int64_t, kWindow> ring_{};
  std::array<std::int64_t, kWindow> scratch_{};
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t max_ever_ns_ = 0;
  std::int64_t total_ns_ = 0;
  std::int64_t total_cpu_ns_ = 0;
  std::uint64_t cpu_count_ = 0;
  std::int64_t cpu_clock_overhead_ns_ = 0;
};

/// The smallest difference of two back-to-back threadCpuNs() reads over a few dozen tries [ns]: the part
/// of the two clock reads that a CPU time taken around a step holds (the exit of the first, the entry of
/// the second system call). Start-up only.
std::int64_t measureThreadCpuClockOverheadNs() noexcept;

}  // namespace toro
