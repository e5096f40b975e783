#include "toro/node/stage.hpp"

#include <iostream>
#include <stdexcept>

#include "toro/core/shutdown.hpp"

namespace toro::node {

std::size_t Stage::join(InputBase& input, JoinRule rule) {
  if (num_joins_ == kMaxJoins) throw std::logic_error("Stage::join: more than kMaxJoins joined inputs");
  joins_[num_joins_] = Join{&input, rule, 0, 0, false};
  return num_joins_++;
}

bool Stage::current(const Join& j, std::uint64_t k) const noexcept {
  if (!j.input->has()) return false;
  return j.rule.tick == JoinRule::Tick::kSame ? j.input->tick() >= k : j.input->tick() + 1 >= k;
}

void Stage::wake(const StageHooks& hooks) noexcept {
  const bool fresh = primary_.drain();
  for (std::size_t i = 0; i < num_joins_; ++i) {
    Join& j = joins_[i];
    // A current sample ends a give-up: the writer is back.
    if (j.input->drain() && current(j, primary_.tick())) {
      j.consecutive_timeouts = 0;
      j.silent = false;
    }
  }
  if (!primary_.has()) return;
  const std::uint64_t k = primary_.tick();
  if (progress_.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
    if (fresh) hooks.publish();
    return;
  }
  if (!progress_.isNew(k)) return;

  const bool lockstep = rt_.options().mode == RunMode::Lockstep;
  bool bounded_wait = false;  // some joined input is waited for, with a bound
  bool timed_out = true;      // every bounded wait needed has run out
  std::int64_t waited_ns = 0;
  for (std::size_t i = 0; i < num_joins_; ++i) {
    const Join& j = joins_[i];
    if (!j.rule.wait) continue;
    if (!lockstep) {
      if (j.rule.required && !j.input->has()) return;
      continue;
    }
    const bool first_tick_previous = j.rule.tick == JoinRule::Tick::kPrevious && k == 0;
    if (first_tick_previous || current(j, k) || j.silent) continue;
    if (j.rule.only_while_matched && j.input->matchedWriters() == 0) continue;
    if (j.rule.lockstep_wait.count() < 0) return;  // waits until it comes
    if (!waiting_) {
      waiting_ = true;
      waiting_since_ns_ = monotonicNs();
    }
    waited_ns = monotonicNs() - waiting_since_ns_;
    bounded_wait = true;
    if (waited_ns < j.rule.lockstep_wait.count()) timed_out = false;
  }
  if (bounded_wait) {
    if (!timed_out) return;
    for (std::size_t i = 0; i < num_joins_; ++i) {  // count the waits that ran out
      Join& j = joins_[i];
      if (!j.rule.wait) continue;
      const bool first_tick_previous = j.rule.tick == JoinRule::Tick::kPrevious && k == 0;
      if (first_tick_previous || current(j, k) || j.silent) continue;
      if (j.rule.only_while_matched && j.input->matchedWriters() == 0) continue;
      ++j.timeouts;
      if (j.rule.give_up_after > 0 && ++j.consecutive_timeouts >= j.rule.give_up_after) {
        j.silent = true;
        std::cerr << rt_.options().process_name << ": no " << j.input->topic() << " for "
                  << j.rule.give_up_after << " ticks in a row; not waiting for it until one arrives\n";
      }
    }
  }
  waiting_ = false;

  const auto t0 = monotonicNs();
  hooks.compute(k);
  hooks.publish();
  rt_.stepStats().record(monotonicNs() - t0);
  progress_.done(k);
  if (hooks.after) hooks.after(k);
}

void Stage::run(StageHooks hooks, std::chrono::nanoseconds idle_wait) {
  if (!hooks.on_request) hooks.on_request = [](const msg::OperatorRequest&) {};
  if (!hooks.report) hooks.report = [] { return StageReport{}; };
  runStageLoop(
      rt_, progress_, [&] { wake(hooks); }, hooks.on_request, hooks.report, idle_wait);
}

void runStageLoop(Runtime& rt, const TickProgress& progress, const std::function<void()>& on_wake,
                  const std::function<void(const msg::OperatorRequest&)>& on_request,
                  const std::function<StageReport()>& report, std::chrono::nanoseconds idle_wait) {
  std::int64_t degraded_until_ns = 0;
  std::string last_event;
  while (!shutdownRequested()) {
    rt.notifier().waitFor(idle_wait);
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
    if (!rt.healthDue()) continue;
    const StageReport r = report();
    msg::ProcessState state = !progress.any ? msg::PROCESS_STARTING : msg::PROCESS_RUNNING;
    if (monotonicNs() < degraded_until_ns) state = msg::PROCESS_DEGRADED;
    if (r.safe_reason != 0) state = msg::PROCESS_SAFE;
    rt.publishHealth(state, r.safe_reason, progress.last, progress.processed,
                     r.message.empty() ? last_event : r.message);
  }
  const StageReport r = report();
  rt.finish(msg::PROCESS_STOPPING, r.safe_reason, progress.last, progress.processed, r.message);
}

}  // namespace toro::node
