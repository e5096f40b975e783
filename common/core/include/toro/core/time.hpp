#pragma once
// Monotonic time for stamps and watchdogs. Control logic never reads the wall clock: in lockstep the
// only time it sees is the tick's sim time carried in the sample header.
#include <cstdint>
#include <ctime>

namespace toro {

/// `clock` (a clock_gettime clock id) in nanoseconds. Real-time safe (a call that never blocks).
inline std::int64_t clockNs(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// CLOCK_MONOTONIC in nanoseconds. Real-time safe (vDSO call, no allocation, never blocks).
inline std::int64_t monotonicNs() noexcept {
  return clockNs(CLOCK_MONOTONIC);
}

/// CPU time of the calling thread in nanoseconds (CLOCK_THREAD_CPUTIME_ID): what a step cost the thread
/// that ran it, whatever else the machine ran meanwhile. Real-time safe (a system call that never blocks,
/// no allocation).
inline std::int64_t threadCpuNs() noexcept {
  return clockNs(CLOCK_THREAD_CPUTIME_ID);
}

}  // namespace toro
