// HwBackend: waiting for the drives' answer to SYNC, and supervising the master. Real-time safe unless
// said otherwise.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "toro/bridge/safety.hpp"
#include "toro/core/time.hpp"
#include "toro/hw_bridge/hw_backend.hpp"

namespace toro::hw_bridge {

// PDO counts of every device before the SYNC, so that awaitFeedback() can tell its answers.
void HwBackend::snapshotPdoCounts() noexcept {
  for (std::size_t p = 0; p < master_->jointCount(); ++p) tpdo_before_[p] = master_->drive(p).tpdoCount;
  for (std::size_t i = 0; i < master_->sensorCount(); ++i) pdo_before_[i] = master_->sensorStatus(i).pdoCount;
}

bool HwBackend::allAnswered() const noexcept {
  for (std::size_t p = 0; p < master_->jointCount(); ++p) {
    if (master_->drive(p).tpdoCount == tpdo_before_[p]) return false;
  }
  for (std::size_t i = 0; i < master_->sensorCount(); ++i) {
    if (master_->sensorStatus(i).pdoCount == pdo_before_[i]) return false;
  }
  return true;
}

// Waits until every drive and sensor has sent a PDO since the SYNC (their answer to it), sleeping on
// the bus sockets, at most until `deadline_ns` (monotonic). Returns whether all answered. Before, the
// answers were read only at the next cycle's start, and whether they had arrived by then (bus time
// ~0.6 ms, plus the emulator's physics step) was a coin toss: the state published was one or two
// cycles old at random. A PDO of the previous SYNC that arrives after the snapshot counts as an answer
// (the bus keeps frame order, so only a late one can). Bounded (deadline and 256 polls), no
// allocation, no exceptions; blocks at most until the deadline.
bool HwBackend::awaitFeedback(std::int64_t deadline_ns) noexcept {
  for (int guard = 0; guard < 256; ++guard) {  // a wake-up per frame: 32 answers + heartbeats
    master_->poll(std::chrono::steady_clock::now());
    if (allAnswered()) return true;
    const std::int64_t left = deadline_ns - monotonicNs();
    if (left <= 0) return false;
    const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
    if (poll_fds_.empty()) {  // a bus without a descriptor (in-process test bus): poll again shortly
      const timespec nap{0, std::min<long>(ts.tv_nsec, 50'000)};
      clock_nanosleep(CLOCK_MONOTONIC, 0, &nap, nullptr);
    } else {
      ::ppoll(poll_fds_.data(), poll_fds_.size(), &ts, nullptr);
    }
  }
  return allAnswered();
}

bool HwBackend::feedbackComplete() noexcept {
  if (feedback_complete_) return true;
  for (std::size_t p = 0; p < master_->jointCount(); ++p) {
    if (master_->drive(p).tpdoCount == 0) return false;
  }
  for (std::size_t i = 0; i < master_->sensorCount(); ++i) {
    if (master_->sensorStatus(i).pdoCount == 0) return false;
  }
  feedback_complete_ = true;
  return true;
}

// Once, when some device has sent no PDO kSilentReportTicks after the start (no RobotState is published
// until every one has): which ones, with bus, name, node and NMT state. Rare: allocates and prints, once
// (an allocation failure only loses the report).
void HwBackend::reportSilentDevices(std::uint64_t tick) noexcept {
  silent_reported_ = true;
  try {
    std::string who;
    std::size_t p = 0, s = 0;
    for (const auto& bus : plan_.buses) {
      for (const auto& d : bus.drives) {
        const auto& st = master_->drive(p++);
        if (st.tpdoCount != 0) continue;
        who += " bus '" + bus.name + "' joint '" + d.joint + "' (node " + std::to_string(d.nodeId) +
               ", NMT " + (st.heartbeatSeen ? canopen::toString(st.nmt) : "no heartbeat") + ");";
      }
      for (const auto& sc : bus.sensors) {
        const auto& st = master_->sensorStatus(s++);
        if (st.pdoCount != 0) continue;
        who += " bus '" + bus.name + "' sensor '" + sc.name + "' (node " + std::to_string(sc.nodeId) +
               ", NMT " + (st.heartbeatSeen ? canopen::toString(st.nmt) : "no heartbeat") + ");";
      }
    }
    std::fprintf(stderr, "hw_bridge: tick %llu: no RobotState yet, no PDO from:%s\n",
                 static_cast<unsigned long long>(tick), who.c_str());
  } catch (...) {
  }
}

// A latched master fault is a drive fault for the rest of the system.
void HwBackend::superviseMaster(bridge::BridgeContext& ctx) noexcept {
  if (master_->nmtStartResends() != nmt_resends_) {
    nmt_resends_ = master_->nmtStartResends();
    std::fprintf(stderr,
                 "hw_bridge: tick %llu: a device stayed pre-operational: NMT start sent again (%llu)\n",
                 static_cast<unsigned long long>(ctx.tick()), static_cast<unsigned long long>(nmt_resends_));
  }
  if (master_->state() != canopen::MasterState::kFault) return;
  if (!(ctx.safeReasons() & bridge::kSafeDriveFault)) {
    describeMasterFault();
    std::fprintf(stderr, "hw_bridge: tick %llu: %s -> safe mode\n",
                 static_cast<unsigned long long>(ctx.tick()), fault_text_.data());
  }
  ctx.trip(bridge::kSafeDriveFault);
}

void HwBackend::describeMasterFault() noexcept {
  const auto& f = master_->firstFault();
  char reasons[128];
  canopen::describeFaults(f.reasons, reasons, sizeof reasons);
  const char* bus = f.bus >= 0 ? plan_.buses[static_cast<std::size_t>(f.bus)].name.c_str() : "-";
  const char* where = f.joint >= 0    ? master_->jointNames()[static_cast<std::size_t>(f.joint)].c_str()
                      : f.sensor >= 0 ? master_->sensorName(static_cast<std::size_t>(f.sensor)).c_str()
                                      : "bus";
  std::snprintf(fault_text_.data(), fault_text_.size(), "CAN fault: %s (bus %s, %s)", reasons, bus, where);
}

// The fault text first: the health message is bounded and the counters matter less than the cause.
void HwBackend::formatStatus(char* buf, std::size_t size) const noexcept {
  std::snprintf(buf, size, "master=%s%s%s late_feedback=%llu incomplete=%llu stretched=%llu",
                canopen::toString(master_->state()), fault_text_[0] ? " " : "", fault_text_.data(),
                static_cast<unsigned long long>(late_feedback_),
                static_cast<unsigned long long>(incomplete_feedback_),
                static_cast<unsigned long long>(stretched_cycles_));
}

}  // namespace toro::hw_bridge
