#pragma once
// Waiting for something another thread or process does (a DDS match, a sample), bounded.
#include <chrono>
#include <thread>

namespace toro::testing {

/// Polls `pred` every `poll` until it holds or `timeout` has passed; returns its last value.
template <class Pred>
bool waitUntil(Pred pred, std::chrono::milliseconds timeout,
               std::chrono::milliseconds poll = std::chrono::milliseconds(5)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(poll);
  }
  return pred();
}

}  // namespace toro::testing
