#include "toro/core/shutdown.hpp"

#include <atomic>
#include <csignal>

namespace toro {
namespace {
std::atomic<bool> g_shutdown{false};
static_assert(std::atomic<bool>::is_always_lock_free, "shutdown flag must be async-signal-safe");
extern "C" void onShutdownSignal(int /*signo*/) { g_shutdown.store(true, std::memory_order_relaxed); }
}  // namespace

void installShutdownHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onShutdownSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking waits return early so loops notice the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool shutdownRequested() noexcept { return g_shutdown.load(std::memory_order_relaxed); }
void requestShutdown() noexcept { g_shutdown.store(true, std::memory_order_relaxed); }

}  // namespace toro
