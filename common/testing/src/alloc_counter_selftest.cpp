// Part of toro_alloc_counter: every test executable that links the hook also proves the hook is active
// (a no-allocation test would otherwise pass on a hook that counts nothing).
#include <gtest/gtest.h>

#include <cstdlib>

#include "toro/testing/alloc_counter.hpp"

namespace {

TEST(AllocationCounter, CountsTheAllocationsOfThisExecutable) {
  void* volatile p = nullptr;  // volatile: the compiler may not elide the malloc/free pair
  long counted = 0;
  {
    toro::testing::AllocationCounter c;
    p = std::malloc(64);
    counted = c.count();
  }
  std::free(p);
  EXPECT_EQ(counted, 1);
}

}  // namespace
