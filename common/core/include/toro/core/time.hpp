#pragma once
// Monotonic time for stamps and watchdogs. Control logic never reads the wall clock: in lockstep the
// only time it sees is the tick's sim time carried in the sample header.
#include <cstdint>
#include <ctime>

namespace toro {

/// CLOCK_MONOTONIC in nanoseconds. Real-time safe (vDSO call, no allocation, never blocks).
inline std::int64_t monotonicNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

/// CPU time of the calling thread in nanoseconds (CLOCK_THREAD_CPUTIME_ID): what a step cost the thread
/// that ran it, whatever else the machine ran meanwhile. Real-time safe (a system call that never blocks,
/// no allocation).
inline std::int64_t threadCpuNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

}  // namespace toro
