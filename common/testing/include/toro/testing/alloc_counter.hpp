#pragma once
// Counting heap allocations in tests of real-time promises ("step() does not allocate"). Linking
// toro_alloc_counter interposes the C allocator of the test executable (malloc, calloc, realloc,
// aligned_alloc, memalign, posix_memalign; operator new and Eigen both end up there) and counts the calls
// made while g_counting is set. Tests only: never link it into a process.
#include <atomic>

namespace toro::testing {

extern std::atomic<bool> g_counting;     ///< count while true
extern std::atomic<long> g_allocations;  ///< allocations counted so far (reset it before counting)

/// Counts the allocations of its lifetime: `AllocationCounter c; work(); EXPECT_EQ(c.count(), 0);`.
class AllocationCounter {
 public:
  AllocationCounter() noexcept {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  long count() const noexcept { return g_allocations.load(); }
};

}  // namespace toro::testing
