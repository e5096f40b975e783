// HwBackend start-up: the --set settings, the bus plan, and the hw_bridge.csv recording.
#include <filesystem>
#include <stdexcept>

#include "toro/hw_bridge/hw_backend.hpp"

namespace toro::hw_bridge {

HwSettings hwSettingsFrom(const NodeOptions& o) {
  HwSettings s;
  s.core.lockstep = false;
  Settings settings("hw_bridge");
  bridge::addCoreSettings(settings, s.core);
  settings
      .number("connect_timeout_ms", 0, 600000, "ms",
              [&s](double v) { s.connect_timeout_ns = static_cast<std::int64_t>(v * 1e6); })
      .number("stop_cycles", 1, 10000, "cycles",
              [&s](double v) { s.stop_cycles = static_cast<std::uint64_t>(v); })
      .number("contact_threshold_n", 0, 10000, "N", [&s](double v) { s.contact_threshold_n = v; })
      .number("feedback_wait_us", 0, 100000, "us",
              [&s](double v) { s.feedback_wait_ns = static_cast<std::int64_t>(v * 1e3); })
      // sim_bridge's variable, which the launcher passes to every bridge: a CAN run has no plant to choose
      .choice("plant", {"bullet", "placeholder"}, [](const std::string&) {});
  settings.apply(o.extra);
  return s;
}

canopen::BusPlan loadCheckedPlan(const NodeOptions& o) {
  try {
    canopen::BusPlan plan = loadPlanForRun(o.config, o.run_dir);
    canopen::checkBusLoad(plan);  // refuses a plan that cannot hold the rate
    return plan;
  } catch (const canopen::BusConfigError& e) {
    throw std::invalid_argument(std::string("hw_bridge: ") + e.what());  // bad bus file: exit code 2
  }
}

// hw_bridge.csv columns: tick, time, safe_reason (in force when the output was sent), master_state,
// master_faults, command_status, then per joint (robot order) tau_requested_<j> (what the bridge passed
// to the master), tau_sent_<j> (the target torque the master encoded, N·m), cw_<j> (controlword sent),
// qd_<j> (velocity a damping output uses: the last one, 0 when older than the PDO timeout).
void HwBackend::openRecording(const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> cols{"tick",         "time",          "safe_reason",
                                "master_state", "master_faults", "command_status"};
  for (const char* g : {"tau_requested", "tau_sent", "cw", "qd"}) {
    for (auto j : kJointNames) cols.push_back(std::string(g) + "_" + std::string(j));
  }
  row_.assign(cols.size(), 0.0);
  recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/hw_bridge.csv", cols);
}

// Real-time safe (CsvRecorder::record).
void HwBackend::recordRow(std::uint64_t tick) noexcept {
  std::size_t i = 0;
  row_[i++] = static_cast<double>(tick);
  row_[i++] = static_cast<double>(tick) / plan_.rateHz;
  row_[i++] = static_cast<double>(sent_reasons_);
  row_[i++] = static_cast<double>(static_cast<int>(master_->state()));
  row_[i++] = static_cast<double>(master_->activeFaults());
  row_[i++] = static_cast<double>(static_cast<int>(last_status_));
  for (int g = 0; g < 4; ++g) {
    for (std::size_t r = 0; r < kNumJoints; ++r) {
      const std::size_t p = static_cast<std::size_t>(map_.plan_of_robot[r]);
      const auto& d = master_->drive(p);
      switch (g) {
        case 0:
          row_[i++] = tau_plan_[p];
          break;
        case 1:
          row_[i++] = scaling_[p].torqueNm(d.lastTargetPermille);
          break;
        case 2:
          row_[i++] = d.lastControlword;
          break;
        default:
          row_[i++] = qd_used_[p];
          break;
      }
    }
  }
  recorder_->record(row_);
}

// The CAN round trip after the core's eight timing columns: feedback_us = SYNC sent -> every PDO
// answering it read (or the wait ended), feedback_complete = 1 when all answered within the wait.
void HwBackend::appendTimingColumns(std::vector<std::string>& columns) const {
  columns.insert(columns.end(), {"feedback_us", "feedback_complete"});
}

void HwBackend::writeTimingExtras(std::span<double> out) const noexcept {
  out[0] = static_cast<double>(feedback_ns_) * 1e-3;
  out[1] = answered_ ? 1.0 : 0.0;
}

}  // namespace toro::hw_bridge
