#include "toro/node/stage.hpp"

#include <iostream>

#include "toro/core/shutdown.hpp"

namespace toro::node {

void runStageLoop(Runtime& rt, TickProgress& progress, const std::function<void()>& on_wake,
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
        last_event = std::string(ev & dds::kEventDeadlineMissed ? "deadline missed on " : "liveliness lost on ") +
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
