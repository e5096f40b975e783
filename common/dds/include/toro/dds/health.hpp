#pragma once
// Per-process health: counters of every endpoint, step-time percentiles, state; published at 10 Hz on
// toro/process_health and written as <run_dir>/health/<process>.json at exit (for tests and summaries).
#include <cstdint>
#include <memory>
#include <string>

#include "toro/core/step_stats.hpp"
#include "toro/dds/types.hpp"

namespace toro::dds {

class HealthPublisher {
 public:
  HealthPublisher(Participant& participant, const std::string& process_name, std::string run_dir);
  ~HealthPublisher();

  /// Publishes a ProcessHealth sample if at least 100 ms passed since the last one (monotonic clock).
  /// Call from the node loop between ticks. Cost: O(window) percentile computation at 10 Hz only.
  void update(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
              std::uint64_t ticks_processed, StepStats& step_stats, const std::string& message);
  /// Writes <run_dir>/health/<process>.json with the final counters (no-op without a run dir).
  void writeFinalReport(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                        std::uint64_t ticks_processed, StepStats& step_stats, const std::string& message) const;

  /// True when the next update() would publish (100 ms since the last sample). Lets a node loop build
  /// its health message only at 10 Hz instead of formatting (and allocating) it every tick.
  bool due() const noexcept;

  /// Sum of deadline-missed events over this process's readers (writers excluded: offered misses are
  /// the writer's own lateness, reported separately in the per-topic list).
  std::uint32_t readerDeadlineMisses() const;

 private:
  void fill(msg::ProcessHealth& h, msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
            std::uint64_t ticks_processed, StepStats& step_stats, const std::string& message) const;

  Participant& participant_;
  std::string process_;
  std::string run_dir_;
  std::unique_ptr<Writer<msg::ProcessHealth>> writer_;
  msg::ProcessHealth sample_;
  std::int64_t last_publish_ns_ = 0;
};

const char* toString(msg::ProcessState s) noexcept;

}  // namespace toro::dds
