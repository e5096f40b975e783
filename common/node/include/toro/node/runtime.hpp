#pragma once
// The thin shell every toro process runs in: options, participant, health, operator requests and the
// per-tick stage helpers. Algorithms never see any of this.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "toro/core/node_options.hpp"
#include "toro/core/step_stats.hpp"
#include "toro/core/time.hpp"
#include "toro/dds/health.hpp"
#include "toro/dds/types.hpp"

namespace toro::node {

/// Copies the tick identity of the input into an output header and stamps it now. Real-time safe.
inline void carryHeader(const msg::TickHeader& in, msg::TickHeader& out) noexcept {
  out.tick(in.tick());
  out.time(in.time());
  out.bridge_stamp_ns(in.bridge_stamp_ns());
  out.source_stamp_ns(monotonicNs());
}

class Runtime {
 public:
  /// Creates the participant (domain, QoS file from the options), the health writer and the operator
  /// request reader. Throws std::runtime_error on a DDS set-up failure. Start-up only.
  explicit Runtime(const NodeOptions& options);
  ~Runtime();

  const NodeOptions& options() const noexcept { return options_; }
  dds::Participant& participant() noexcept { return *participant_; }
  dds::Notifier& notifier() noexcept { return notifier_; }
  StepStats& stepStats() noexcept { return step_stats_; }
  const char* periodicProfile() const noexcept { return dds::periodicProfile(options_.mode); }

  /// Calls `handle` for every operator request addressed to this process (target empty or equal to the
  /// process name), in arrival order. OP_STOP is handled here (requests shutdown) and also passed on.
  void pollOperatorRequests(const std::function<void(const msg::OperatorRequest&)>& handle);

  /// True when publishHealth() would publish now: build the health message only then (10 Hz), never
  /// per tick.
  bool healthDue() const noexcept { return health_->due(); }
  /// Health at 10 Hz (see dds::HealthPublisher). Call between ticks.
  void publishHealth(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
                     std::uint64_t ticks_processed, const std::string& message);
  /// Writes the final health report into the run folder. Call once before exit.
  void finish(msg::ProcessState state, std::uint32_t safe_reason, std::uint64_t last_tick,
              std::uint64_t ticks_processed, const std::string& message);

  std::uint32_t readerDeadlineMisses() const { return health_->readerDeadlineMisses(); }

 private:
  NodeOptions options_;
  std::unique_ptr<dds::Participant> participant_;
  dds::Notifier notifier_;
  StepStats step_stats_;
  std::unique_ptr<dds::HealthPublisher> health_;
  std::unique_ptr<dds::Reader<msg::OperatorRequest>> operator_reader_;
  msg::OperatorRequest request_;
};

/// Runs `body` with the process's options, turning exceptions at start-up into a message on stderr and
/// exit code 2 (bad input) or 1 (runtime failure). Installs the shutdown handlers. With TORO_MLOCKALL=1 in
/// the environment (toro_launch sets it from a profile's scheduling.mlockall) it first calls
/// mlockall(MCL_CURRENT | MCL_FUTURE), warning on stderr and going on if that is refused.
int runMain(const std::string& process_name, int argc, char** argv, bool is_bridge,
            const std::function<int(const NodeOptions&)>& body);

/// Reserves the capacity of every per-joint sequence of a sample so that taking samples into it and
/// filling it per tick never allocates.
void reserveJointSequences(msg::RobotState& s);
void reserveJointSequences(msg::EstimatedState& s);
void reserveJointSequences(msg::PlannerCommand& s);
void reserveJointSequences(msg::MotionCommand& s);
void reserveJointSequences(msg::JointCommand& s);
void reserveJointSequences(msg::WbcStatus& s);
inline void reserveJointSequences(msg::GroundTruth&) noexcept {}  // fixed-size fields only

}  // namespace toro::node
