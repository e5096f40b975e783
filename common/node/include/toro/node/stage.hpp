#pragma once
// Building blocks of a pipeline stage: an input that keeps the newest sample by tick, and the loop that
// waits for data, steps, reacts to DDS events and reports health.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "toro/node/runtime.hpp"

namespace toro::node {

/// A periodic input of a stage: drains its reader and keeps the sample with the highest tick.
template <class Msg>
class Input {
 public:
  Input(Runtime& rt, const char* topic)
      : reader_(rt.participant().makeReader<Msg>(topic, rt.periodicProfile(), &rt.notifier())) {
    reserveJointSequences(latest_);
    reserveJointSequences(scratch_);
  }

  /// Takes every pending sample; keeps the newest tick. True if any sample arrived. Real-time safe once
  /// sequences are reserved (samples are swapped, not copied).
  bool drain() noexcept {
    bool got = false;
    while (reader_->take(scratch_)) {
      got = true;
      if (!has_ || scratch_.header().tick() >= latest_.header().tick()) {
        std::swap(latest_, scratch_);
        has_ = true;
      }
    }
    return got;
  }
  bool has() const noexcept { return has_; }
  std::uint64_t tick() const noexcept { return latest_.header().tick(); }
  bool hasTick(std::uint64_t k) const noexcept { return has_ && tick() == k; }
  const Msg& latest() const noexcept { return latest_; }
  dds::Reader<Msg>& reader() noexcept { return *reader_; }

 private:
  std::unique_ptr<dds::Reader<Msg>> reader_;
  Msg latest_;
  Msg scratch_;
  bool has_ = false;
};

/// What a stage reports about itself each loop iteration.
struct StageReport {
  std::uint32_t safe_reason = 0;
  std::string message;
};

/// Tracks which tick a stage computed last, so resent inputs (the lockstep bridge re-publishes a tick
/// until it gets its command) re-publish the stage's last outputs instead of recomputing.
struct TickProgress {
  bool any = false;
  std::uint64_t last = 0;
  std::uint64_t processed = 0;
  bool isNew(std::uint64_t k) const noexcept { return !any || k > last; }
  bool isRepeat(std::uint64_t k) const noexcept { return any && k == last; }
  void done(std::uint64_t k) noexcept {
    any = true;
    last = k;
    ++processed;
  }
};

/// Runs a stage until shutdown: wait for data (at most `idle_wait`), call `on_wake`, account DDS events
/// of every endpoint (deadline misses and liveliness losses mark the process degraded for a second),
/// pass operator requests to `on_request`, publish health. Returns after writing the final report.
void runStageLoop(Runtime& rt, TickProgress& progress, const std::function<void()>& on_wake,
                  const std::function<void(const msg::OperatorRequest&)>& on_request,
                  const std::function<StageReport()>& report,
                  std::chrono::nanoseconds idle_wait = std::chrono::milliseconds(20));

}  // namespace toro::node
