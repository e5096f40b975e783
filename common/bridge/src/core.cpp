#include "toro/bridge/core.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "toro/core/node_options.hpp"

namespace toro::bridge {

void addCoreSettings(Settings& settings, CoreSettings& s) {
  settings
      .number("realtime_max_lag", 1, 1000, "ticks",
              [&s](double v) { s.realtime_max_lag = static_cast<std::uint64_t>(v); })
      .number("startup_timeout_ms", 1, 600000, "ms",
              [&s](double v) { s.startup_timeout_ns = static_cast<std::int64_t>(v * 1e6); });
  addLockstepCommandDelay(settings, s.lockstep_command_delay);
}

BridgeCore::BridgeCore(const char* name, const CoreSettings& settings, BridgeBackend& backend)
    : name_(name), settings_(settings), backend_(backend) {
  const std::size_t n = backend_.numJoints();
  torque_.assign(n, 0.0);
  damping_.assign(n, settings_.default_damping);
  limits_.num_joints = n;
  limits_.max_damping = settings_.max_damping;
  limits_.max_tick_lag = settings_.lockstep ? settings_.lockstep_command_delay : settings_.realtime_max_lag;
}

Intake BridgeCore::offer(const CommandView& c, std::int64_t now_ns) noexcept {
  const std::uint64_t k = c.tick;
  if (settings_.lockstep && k + settings_.lockstep_command_delay < tick_) {
    ++late_;  // a late answer to a tick that already timed out: ignored, counted
    return Intake::kLate;
  }
  const CommandVerdict verdict = checkCommand(c.torque, c.damping, k, tick_, limits_);
  if (verdict == CommandVerdict::kStaleTick) {
    // Realtime: older than the allowed lag is late, not malformed. Never used; the watchdog on the
    // newest command's tick decides (and is armed only by a command that arrived in time).
    ++late_;
    return Intake::kLate;
  }
  if (verdict != CommandVerdict::kOk) {
    if (!(safety_.reasons() & kSafeMalformedCommand)) {
      std::fprintf(stderr, "%s: malformed JointCommand for tick %llu at tick %llu: %s -> safe mode\n", name_,
                   static_cast<unsigned long long>(k), static_cast<unsigned long long>(tick_),
                   toString(verdict));
    }
    safety_.trip(kSafeMalformedCommand);
    ++malformed_;
    return Intake::kMalformed;
  }
  std::copy(c.torque.begin(), c.torque.end(), torque_.begin());
  damping_mode_ = c.damping_mode;
  has_sender_damping_ = !c.damping.empty();
  if (has_sender_damping_) std::copy(c.damping.begin(), c.damping.end(), damping_.begin());
  last_command_tick_ = k;
  // State -> torque latency: from the publication of the RobotState the command answers (bridge stamp
  // carried through every stage) to the bridge taking it now, and to its arrival (the transport's
  // delivery) when known. Diagnostics only.
  latency_ns_ = now_ns - c.bridge_stamp_ns;
  arrival_latency_ns_ = c.arrival_ns > 0 ? c.arrival_ns - c.bridge_stamp_ns : -1;
  fresh_ = true;
  ever_commanded_ = true;
  return Intake::kApplied;
}

void BridgeCore::deadlineMissed() noexcept {
  if (!ever_commanded_) return;
  if (!(safety_.reasons() & kSafeDeadlineMissed))
    std::fprintf(stderr, "%s: JointCommand deadline missed -> safe mode\n", name_);
  safety_.trip(kSafeDeadlineMissed);
}

LockstepAction BridgeCore::lockstepStep(bool have_command, std::int64_t now_ns) noexcept {
  const std::uint64_t delay = settings_.lockstep_command_delay;
  if (have_command || (delay > 0 && ever_commanded_ && tick_ <= delay)) return LockstepAction::kAdvance;
  const std::int64_t timeout = ever_commanded_ ? settings_.command_timeout_ns : settings_.startup_timeout_ns;
  if (now_ns - waiting_since_ns_ > timeout) {
    safety_.trip(ever_commanded_ ? kSafeCommandTimeout : kSafeStartup);
    ++watchdog_trips_;
    return LockstepAction::kAdvance;  // steps with the safe output
  }
  if (now_ns - last_send_ns_ > settings_.resend_ns) {
    last_send_ns_ = now_ns;
    return LockstepAction::kResend;
  }
  return LockstepAction::kWait;
}

void BridgeCore::realtimeWatchdog(std::int64_t since_start_ns) noexcept {
  if (ever_commanded_ && tick_ > last_command_tick_ + settings_.realtime_max_lag) {
    if (!(safety_.reasons() & kSafeCommandTimeout)) ++watchdog_trips_;
    safety_.trip(kSafeCommandTimeout);
  } else if (!ever_commanded_ && since_start_ns > settings_.startup_timeout_ns) {
    safety_.trip(kSafeStartup);
  }
}

TickOutput BridgeCore::output(bool stopping) const noexcept {
  TickOutput out;
  out.torque = torque_;
  out.damping = damping_;
  out.safe_reasons = safety_.reasons();
  out.stopping = stopping;
  const bool armed = !safety_.safe() && !stopping && ever_commanded_;
  if (armed && !damping_mode_)
    out.kind = TickOutput::Kind::kCommand;
  else if (armed && has_sender_damping_)
    out.kind = TickOutput::Kind::kSenderDamping;
  else
    out.kind = TickOutput::Kind::kSafeState;
  return out;
}

void BridgeCore::requestSafeMode() {
  safety_.trip(kSafeOperator);
  std::fprintf(stderr, "%s: operator requested safe mode\n", name_);
}

bool BridgeCore::requestRearm() {
  if (!backend_.rearm()) return false;
  // A command older than the re-arm must not restart the realtime watchdog in a tripped state.
  last_command_tick_ = std::max(last_command_tick_, tick_);
  const bool was = safety_.rearm();
  std::fprintf(stderr, "%s: re-armed by operator%s\n", name_, was ? "" : " (was not in safe mode)");
  return true;
}

void BridgeCore::formatStatus(char* buf, std::size_t size, std::uint64_t overruns) const noexcept {
  char head[224];
  backend_.formatStatus(head, sizeof head);
  std::snprintf(buf, size, "%s%s%s reasons=%u malformed=%llu late=%llu watchdog=%llu overruns=%llu rearms=%u",
                safety_.safe() ? "SAFE" : "running", head[0] ? " " : "", head, safety_.reasons(),
                static_cast<unsigned long long>(malformed_), static_cast<unsigned long long>(late_),
                static_cast<unsigned long long>(watchdog_trips_), static_cast<unsigned long long>(overruns),
                safety_.rearmCount());
}

std::int64_t nextCycleStart(std::int64_t previous_start_ns, std::int64_t now_ns, std::int64_t period_ns,
                            bool skip_missed, bool* skipped) noexcept {
  std::int64_t next = previous_start_ns + period_ns;
  *skipped = false;
  if (const std::int64_t late = now_ns - next; skip_missed && late > period_ns) {
    next += (late / period_ns) * period_ns;
    *skipped = true;
  }
  return next;
}

}  // namespace toro::bridge
