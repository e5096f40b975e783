#pragma once
// A pipeline stage, generically: inputs that keep the newest sample by tick, the join of secondary inputs
// to the tick of the primary one, the answer to re-sent ticks, the loop that waits for data, steps, reacts
// to DDS events and reports health. A service node only declares its inputs, outputs and hooks.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "toro/node/runtime.hpp"

namespace toro::node {

/// The tick bookkeeping of an input, whatever its message type (what a Stage joins on).
class InputBase {
 public:
  virtual ~InputBase() = default;
  /// Takes every pending sample, keeps the newest tick. True if any sample arrived. Real-time safe.
  virtual bool drain() noexcept = 0;
  /// Writers currently matched with this input's reader.
  virtual std::size_t matchedWriters() const noexcept = 0;
  virtual const char* topic() const noexcept = 0;
  bool has() const noexcept { return has_; }
  std::uint64_t tick() const noexcept { return tick_; }
  bool hasTick(std::uint64_t k) const noexcept { return has_ && tick_ == k; }

 protected:
  bool has_ = false;
  std::uint64_t tick_ = 0;
};

/// A periodic input of a stage: drains its reader and keeps the sample with the highest tick.
template <class Msg>
class Input final : public InputBase {
 public:
  /// `on_sample`, if given, sees every sample taken (oldest first), not only the newest. Start-up only.
  Input(Runtime& rt, const char* topic, std::function<void(const Msg&)> on_sample = {})
      : reader_(rt.participant().makeReader<Msg>(topic, rt.periodicProfile(), &rt.notifier())),
        on_sample_(std::move(on_sample)) {
    reserveJointSequences(latest_);
    reserveJointSequences(scratch_);
  }

  /// Real-time safe once sequences are reserved (samples are swapped, not copied).
  bool drain() noexcept override {
    bool got = false;
    while (reader_->take(scratch_)) {
      got = true;
      if (on_sample_) on_sample_(scratch_);
      if (!has_ || scratch_.header().tick() >= latest_.header().tick()) {
        std::swap(latest_, scratch_);
        has_ = true;
        tick_ = latest_.header().tick();
      }
    }
    return got;
  }
  std::size_t matchedWriters() const noexcept override {
    return static_cast<std::size_t>(std::max(reader_->matched(), 0));
  }
  const char* topic() const noexcept override { return reader_->topic().c_str(); }
  const Msg& latest() const noexcept { return latest_; }
  dds::Reader<Msg>& reader() noexcept { return *reader_; }

 private:
  std::unique_ptr<dds::Reader<Msg>> reader_;
  std::function<void(const Msg&)> on_sample_;
  Msg latest_;
  Msg scratch_;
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

/// How a stage joins a secondary input to tick k of its primary input.
struct JoinRule {
  /// Which tick of the input belongs to tick k: k itself (or later), or k - 1 (or later).
  enum class Tick { kSame, kPrevious };
  Tick tick = Tick::kSame;
  /// Realtime: compute tick k only once this input has any sample (lockstep always waits for its tick).
  bool required = false;
  /// Lockstep: the longest wait for the input's tick; negative: wait until it comes. After a bounded wait
  /// the stage computes without it (the timeout is counted).
  std::chrono::nanoseconds lockstep_wait{-1};
  /// Lockstep: wait only while a writer of the input is matched (a process that is not there is not
  /// waited for).
  bool only_while_matched = false;
  /// False: the input is only drained each wake (its samples seen, its newest kept), never waited for.
  bool wait = true;
  /// After this many consecutive timeouts the stage stops waiting for the input until a current sample
  /// arrives again (0: never): a silent writer costs a few bounded waits, not one per tick.
  int give_up_after = 0;
};

/// The per-tick work of a stage. `compute` fills the outputs of tick k, `publish` writes them (also to
/// answer a re-sent tick), `after` does the bookkeeping that is not on the tick's critical path (recording,
/// log lines). All three are called from the stage loop and must be real-time safe.
struct StageHooks {
  std::function<void(std::uint64_t k)> compute;
  std::function<void()> publish;
  std::function<void(std::uint64_t k)> after;
  std::function<void(const msg::OperatorRequest&)> on_request;
  /// Health message and safe reason; called at 10 Hz and once at the end (shutdownRequested() is then true).
  std::function<StageReport()> report;
};

/// The join of a stage, without DDS: which tick is computed when. Tick k is computed once: when the
/// primary input brings it, the joined inputs are there (or were waited for long enough, JoinRule) and it
/// is newer than the last computed one; a re-sent tick k is answered by re-publishing.
class TickJoin {
 public:
  static constexpr std::size_t kMaxJoins = 4;
  enum class Action : std::uint8_t { kNone, kRepublish, kCompute };

  /// `process_name` names the process in the give-up line on stderr.
  TickJoin(RunMode mode, std::string process_name, InputBase& primary)
      : mode_(mode), process_name_(std::move(process_name)), primary_(primary) {}

  /// Adds a joined input. Start-up only; returns the join's index (for timeouts()/silent()). Throws
  /// std::logic_error beyond kMaxJoins.
  std::size_t join(InputBase& input, JoinRule rule);
  /// Adds an input that is drained each wake but never waited for. Start-up only.
  void drainAlso(InputBase& input) { join(input, JoinRule{.wait = false}); }

  /// Drains every input and says what to do now; kCompute means tick primary().tick(), to be confirmed
  /// with done() once computed and published. Real-time safe (bounded: kMaxJoins inputs; one stderr line
  /// per give-up, which is rare).
  Action next() noexcept;
  void done(std::uint64_t k) noexcept { progress_.done(k); }

  const InputBase& primary() const noexcept { return primary_; }
  const TickProgress& progress() const noexcept { return progress_; }
  /// Bounded waits of join `i` that timed out.
  std::uint64_t timeouts(std::size_t i) const noexcept { return joins_[i].timeouts; }
  /// Whether join `i` is given up on (JoinRule::give_up_after) until a current sample arrives.
  bool silent(std::size_t i) const noexcept { return joins_[i].silent; }

 private:
  struct Join {
    InputBase* input = nullptr;
    JoinRule rule;
    std::uint64_t timeouts = 0;
    int consecutive_timeouts = 0;
    bool silent = false;
  };
  static bool current(const Join& j, std::uint64_t k) noexcept;
  /// Lockstep: join j still has to be waited for at tick k.
  bool pending(const Join& j, std::uint64_t k) const noexcept;

  RunMode mode_;
  std::string process_name_;
  InputBase& primary_;
  std::array<Join, kMaxJoins> joins_{};
  std::size_t num_joins_ = 0;
  TickProgress progress_;
  bool waiting_ = false;
  std::int64_t waiting_since_ns_ = 0;
};

/// A stage of the tick chain: a TickJoin on its inputs and the hooks that compute and publish.
class Stage {
 public:
  static constexpr std::size_t kMaxJoins = TickJoin::kMaxJoins;

  Stage(Runtime& rt, InputBase& primary)
      : rt_(rt), join_(rt.options().mode, rt.options().process_name, primary) {}

  /// See TickJoin::join / drainAlso. Start-up only.
  std::size_t join(InputBase& input, JoinRule rule) { return join_.join(input, rule); }
  void drainAlso(InputBase& input) { join_.drainAlso(input); }
  /// Lockstep: the first computed tick is published only once `writer` knows a reader, or after
  /// kFirstPublishHold. Discovery matches the two ends of a topic one after the other: the lockstep bridge
  /// starts when its JointCommand reader knows the wbc's writer, and across a link the writer may learn of
  /// the reader later; a best-effort sample written before that goes to nobody (the bridge's 100 ms re-send
  /// then recovers it, with every stage answering the tick twice). The answer is held, not waited for: the
  /// wake runs on Fast DDS's receive thread, which must not block; the next wake that sees the match (the
  /// loop's timed wake at the latest, `idle_wait` apart) publishes it. Any matched reader ends the hold
  /// (a monitor such as toro_topic reading the topic on the controllers' host would end it before the
  /// bridge's is known). Start-up only; at most one writer.
  void holdFirstPublishUntilMatched(const dds::EndpointBase& writer) { first_publish_writer_ = &writer; }
  static constexpr std::chrono::milliseconds kFirstPublishHold{2000};

  /// Runs until shutdown (then writes the final health report). `idle_wait`: the longest sleep without data.
  void run(StageHooks hooks, std::chrono::nanoseconds idle_wait = std::chrono::milliseconds(5));

  const TickProgress& progress() const noexcept { return join_.progress(); }
  std::uint64_t timeouts(std::size_t i) const noexcept { return join_.timeouts(i); }
  bool silent(std::size_t i) const noexcept { return join_.silent(i); }

 private:
  /// One wake-up: compute (timed) or re-publish; publishes a held first answer once due. Real-time safe.
  void wake(const StageHooks& hooks) noexcept;
  /// Whether the first answer is still to be held (holdFirstPublishUntilMatched).
  bool holdFirstPublish() const noexcept;

  Runtime& rt_;
  TickJoin join_;
  const dds::EndpointBase* first_publish_writer_ = nullptr;
  bool first_publish_held_ = false;
  std::int64_t first_publish_since_ns_ = 0;
};

/// Runs a stage loop until shutdown. `on_wake` runs in place on the thread that delivers each sample
/// (dds::Notifier::runInPlace: Fast DDS's receive thread, one wake-up per sample), and on this thread at
/// each timed wake-up (at most `idle_wait` apart: bounded lockstep waits run out here), which also accounts
/// DDS events of every endpoint (deadline misses and liveliness losses mark the process degraded for a
/// second), passes operator requests to `on_request` and publishes health, never overlapping `on_wake`.
/// Returns after writing the final report.
/// (Stage::run uses it; processes that are no tick-driven stage may call it directly.)
void runStageLoop(Runtime& rt, const TickProgress& progress, const std::function<void()>& on_wake,
                  const std::function<void(const msg::OperatorRequest&)>& on_request,
                  const std::function<StageReport()>& report,
                  std::chrono::nanoseconds idle_wait = std::chrono::milliseconds(20));

}  // namespace toro::node
