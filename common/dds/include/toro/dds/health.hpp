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
  /// Call from the node loop between ticks. Cost: O(window) percentile computation and one getrusage()
  /// at 10 Hz only.
  void update(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
              std::uint64_t ticks_processed, StepStats& step_stats, const std::string& message);
  /// Writes <run_dir>/health/<process>.json with the final counters (no-op without a run dir), with the
  /// process's CPU time per tick (cpuPerTick()).
  void writeFinalReport(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                        std::uint64_t ticks_processed, StepStats& step_stats,
                        const std::string& message) const;

  /// True when the next update() would publish (100 ms since the last sample). Lets a node loop build
  /// its health message only at 10 Hz instead of formatting (and allocating) it every tick.
  bool due() const noexcept;

  /// Sum of deadline-missed events over this process's readers (writers excluded: offered misses are
  /// the writer's own lateness, reported separately in the per-topic list).
  std::uint32_t readerDeadlineMisses() const;

  /// CPU time of the whole process (every thread: the loop and Fast DDS's) per tick, measured with
  /// getrusage(RUSAGE_SELF) at the health rate between the first sample with ticks processed and the
  /// last one in which the tick count advanced: start-up and the idle end of a run are left out.
  /// Over the same window, from StepStats: the steps' mean duration (wall clock) and their CPU time per
  /// tick; us_per_tick minus step_cpu_us_per_tick is what a tick costs the process around its step
  /// (taking samples, wake-ups, recording, health).
  struct CpuPerTick {
    double us_per_tick = 0.0;            // 0 until two samples with progress
    double step_us_per_tick = 0.0;       // the timed steps (compute + publish), wall clock, per tick
    double step_cpu_us_per_tick = -1.0;  // their CPU time per tick (from the sampled steps, StepStats::
                                         // kCpuSampleEvery); < 0: the steps carry no CPU time
    double switches_per_tick = 0.0;      // voluntary context switches (threads blocking, i.e. wake-ups)
    std::uint64_t ticks = 0;             // ticks in the measured window
    double total_s = 0.0;                // user + system time of the process so far, start-up included
  };
  CpuPerTick cpuPerTick() const noexcept;

 private:
  void fill(msg::ProcessHealth& h, msg::ProcessState state, std::uint32_t safe_reason,
            std::uint64_t last_tick, std::uint64_t ticks_processed, StepStats& step_stats,
            const std::string& message) const;

  Participant& participant_;
  std::string process_;
  std::string run_dir_;
  std::unique_ptr<Writer<msg::ProcessHealth>> writer_;
  void sampleCpu(std::uint64_t ticks_processed, const StepStats& step_stats) noexcept;

  msg::ProcessHealth sample_;
  std::int64_t last_publish_ns_ = 0;
  // CPU accounting (see cpuPerTick()): the first and the last sample with progress, in ns of CPU time.
  struct CpuSample {
    std::int64_t cpu_ns = 0;
    std::int64_t switches = 0;
    std::uint64_t ticks = 0;
    std::int64_t step_ns = 0;      // StepStats::totalNs()
    std::int64_t step_cpu_ns = 0;  // StepStats::totalCpuNs()
    std::uint64_t step_cpu_count = 0;
    std::uint64_t steps = 0;  // StepStats::count()
  };
  bool cpu_started_ = false;
  CpuSample cpu_first_, cpu_last_;
};

const char* toString(msg::ProcessState s) noexcept;

}  // namespace toro::dds
