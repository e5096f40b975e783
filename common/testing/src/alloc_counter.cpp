#include "toro/testing/alloc_counter.hpp"

#include <cstddef>

// glibc's names (readability-identifier-naming does not apply to them).
extern "C" {
// NOLINTBEGIN(readability-identifier-naming)
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* ptr);
// NOLINTEND(readability-identifier-naming)
}

namespace toro::testing {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace toro::testing

namespace {
void count() noexcept {
  if (toro::testing::g_counting.load(std::memory_order_relaxed)) {
    toro::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

// glibc exports its allocator as __libc_*: the interposers count and forward.
extern "C" {
void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) {
  count();
  return __libc_realloc(ptr, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count();
  *out = __libc_memalign(alignment, size);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* ptr) {
  __libc_free(ptr);
}
}
