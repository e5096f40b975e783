#include "toro/node/stage.hpp"

#include <iostream>
#include <stdexcept>

#include "toro/core/shutdown.hpp"

namespace toro::node {

std::size_t TickJoin::join(InputBase& input, JoinRule rule) {
  if (num_joins_ == kMaxJoins) throw std::logic_error("TickJoin::join: more than kMaxJoins joined inputs");
  joins_[num_joins_] = Join{&input, rule, 0, 0, false};
  return num_joins_++;
}

bool TickJoin::current(const Join& j, std::uint64_t k) noexcept {
  if (!j.input->has()) return false;
  return j.rule.tick == JoinRule::Tick::kSame ? j.input->tick() >= k : j.input->tick() + 1 >= k;
}

bool TickJoin::pending(const Join& j, std::uint64_t k) const noexcept {
  if (!j.rule.wait || j.silent || current(j, k)) return false;
  if (j.rule.tick == JoinRule::Tick::kPrevious && k == 0) return false;  // tick 0 has no previous tick
  return !(j.rule.only_while_matched && j.input->matchedWriters() == 0);
}

TickJoin::Action TickJoin::next() noexcept {
  const bool fresh = primary_.drain();
  for (std::size_t i = 0; i < num_joins_; ++i) {
    Join& j = joins_[i];
    if (j.input->drain() && current(j, primary_.tick())) {  // a current sample ends a give-up
      j.consecutive_timeouts = 0;
      j.silent = false;
    }
  }
  if (!primary_.has()) return Action::kNone;
  const std::uint64_t k = primary_.tick();
  if (progress_.isRepeat(k)) return fresh ? Action::kRepublish : Action::kNone;
  if (!progress_.isNew(k)) return Action::kNone;

  if (mode_ == RunMode::kRealtime) {
    for (std::size_t i = 0; i < num_joins_; ++i) {
      if (joins_[i].rule.wait && joins_[i].rule.required && !joins_[i].input->has()) return Action::kNone;
    }
    return Action::kCompute;
  }
  bool bounded = false;   // some input is waited for with a bound
  bool timed_out = true;  // ... and every such bound has run out
  for (std::size_t i = 0; i < num_joins_; ++i) {
    const Join& j = joins_[i];
    if (!pending(j, k)) continue;
    if (j.rule.lockstep_wait.count() < 0) return Action::kNone;  // waits until it comes
    if (!waiting_) {
      waiting_ = true;
      waiting_since_ns_ = monotonicNs();
    }
    bounded = true;
    if (monotonicNs() - waiting_since_ns_ < j.rule.lockstep_wait.count()) timed_out = false;
  }
  if (bounded && !timed_out) return Action::kNone;
  for (std::size_t i = 0; bounded && i < num_joins_; ++i) {  // count the waits that ran out
    Join& j = joins_[i];
    if (!pending(j, k)) continue;
    ++j.timeouts;
    if (j.rule.give_up_after > 0 && ++j.consecutive_timeouts >= j.rule.give_up_after) {
      j.silent = true;
      std::cerr << process_name_ << ": no " << j.input->topic() << " for " << j.rule.give_up_after
                << " ticks in a row; not waiting for it until one arrives\n";
    }
  }
  waiting_ = false;
  return Action::kCompute;
}

bool Stage::holdFirstPublish() const noexcept {
  return first_publish_writer_->stats().matched.load(std::memory_order_relaxed) <= 0 &&
         monotonicNs() - first_publish_since_ns_ < std::chrono::nanoseconds(kFirstPublishHold).count();
}

void Stage::wake(const StageHooks& hooks) noexcept {
  const TickJoin::Action action = join_.next();
  // Only the first computed tick is held: a re-send of it changes nothing here, and no newer tick can
  // come meanwhile (the lockstep bridge waits for this answer), so returning without `action` loses none.
  if (first_publish_held_) {
    if (holdFirstPublish()) return;
    first_publish_held_ = false;
    hooks.publish();
    return;
  }
  switch (action) {
    case TickJoin::Action::kNone:
      return;
    case TickJoin::Action::kRepublish:  // a re-sent tick: answer again, downstream may have missed it
      hooks.publish();
      return;
    case TickJoin::Action::kCompute:
      break;
  }
  const std::uint64_t k = join_.primary().tick();
  const auto t0 = monotonicNs();
  const std::int64_t c0 = rt_.stepStats().cpuStart();
  hooks.compute(k);
  if (first_publish_writer_ != nullptr && !join_.progress().any && rt_.options().mode == RunMode::kLockstep) {
    first_publish_since_ns_ = t0;
    first_publish_held_ = holdFirstPublish();
  }
  if (!first_publish_held_) hooks.publish();
  rt_.stepStats().record(monotonicNs() - t0, StepStats::cpuSince(c0));
  join_.done(k);
  if (hooks.after) hooks.after(k);
}

void Stage::run(StageHooks hooks, std::chrono::nanoseconds idle_wait) {
  if (!hooks.on_request) hooks.on_request = [](const msg::OperatorRequest&) {};
  if (!hooks.report) hooks.report = [] { return StageReport{}; };
  runStageLoop(
      rt_, join_.progress(), [&] { wake(hooks); }, hooks.on_request, hooks.report, idle_wait);
}

void runStageLoop(Runtime& rt, const TickProgress& progress, const std::function<void()>& on_wake,
                  const std::function<void(const msg::OperatorRequest&)>& on_request,
                  const std::function<StageReport()>& report, std::chrono::nanoseconds idle_wait) {
  std::int64_t degraded_until_ns = 0;
  std::string last_event;
  // The tick runs where its data arrives (Fast DDS's receive thread): one wake-up per sample instead of
  // two. This thread keeps the housekeeping and the bounded lockstep waits (on_wake at each timed wake).
  rt.notifier().runInPlace(on_wake);
  while (!shutdownRequested()) {
    rt.notifier().waitFor(idle_wait);
    rt.notifier().exclusive([&] {
      on_wake();
      for (dds::EndpointBase* e : rt.participant().endpoints()) {
        const std::uint32_t ev = e->takeEvents();
        if (ev & (dds::kEventDeadlineMissed | dds::kEventLivelinessLost)) {
          degraded_until_ns = monotonicNs() + 1'000'000'000;
          last_event =
              std::string(ev & dds::kEventDeadlineMissed ? "deadline missed on " : "liveliness lost on ") +
              e->topic();
          std::cerr << rt.options().process_name << ": " << last_event << " (total "
                    << e->stats().deadline_missed.load() << " misses)\n";
        }
      }
      rt.pollOperatorRequests(on_request);
      // The report formats strings: build it only when a health sample is due (10 Hz), not per tick.
      if (!rt.healthDue()) return;
      const StageReport r = report();
      msg::ProcessState state = !progress.any ? msg::PROCESS_STARTING : msg::PROCESS_RUNNING;
      if (monotonicNs() < degraded_until_ns) state = msg::PROCESS_DEGRADED;
      if (r.safe_reason != 0) state = msg::PROCESS_SAFE;
      rt.publishHealth(state, r.safe_reason, progress.last, progress.processed,
                       r.message.empty() ? last_event : r.message);
    });
  }
  rt.notifier().stopInPlace();
  const StageReport r = report();
  rt.finish(msg::PROCESS_STOPPING, r.safe_reason, progress.last, progress.processed, r.message);
}

}  // namespace toro::node
