#include "toro/hw_bridge/hw_backend.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "toro/bridge/safety.hpp"
#include "toro/core/time.hpp"

namespace toro::hw_bridge {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::unique_ptr<can::CanBus>> openBuses(const canopen::BusPlan& plan, std::int64_t timeout_ns) {
  std::vector<std::unique_ptr<can::CanBus>> buses;
  const auto deadline = Clock::now() + std::chrono::nanoseconds(timeout_ns);
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    for (;;) {
      try {
        buses.push_back(can::makeBus(canopen::makeBusConfig(plan, b)));
        break;
      } catch (const std::runtime_error& e) {
        // The user-space hubs are up only once the drive emulator has built its world: wait for them.
        if (plan.transport != can::BusConfig::Kind::kUserSpace || Clock::now() > deadline) {
          throw std::runtime_error(std::string("hw_bridge: cannot open CAN bus '") + plan.buses[b].name +
                                   "': " + e.what());
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  }
  return buses;
}

// The feedback wait of the run; a wait longer than the cycle stretches it, for the emulator only.
// Checked before any bus is opened.
std::int64_t feedbackWaitNs(const canopen::BusPlan& plan, const HwSettings& s) {
  const std::int64_t wait_ns =
      s.feedback_wait_ns >= 0 ? s.feedback_wait_ns : static_cast<std::int64_t>(plan.feedbackWaitUs) * 1000;
  if (wait_ns > static_cast<std::int64_t>(1e9 / plan.rateHz)) {
    if (plan.transport != can::BusConfig::Kind::kUserSpace) {
      throw std::invalid_argument(
          plan.sourceFile + ": timing.feedback_wait_us " + std::to_string(wait_ns / 1000) +
          (s.feedback_wait_ns >= 0 ? " (--set feedback_wait_us)" : "") +
          " is longer than the cycle, which stretches it: refused on socketcan (drives in "
          "cyclic synchronous mode need a fixed SYNC period; emulation only)");
    }
    std::cerr << "hw_bridge: feedback wait " << wait_ns / 1000
              << " us is longer than the cycle: the cycle stretches until the drives answer (EMULATION ONLY, "
                 "never on the robot)\n";
  }
  return wait_ns;
}

}  // namespace

HwBackend::HwBackend(canopen::BusPlan plan, const HwSettings& settings, const std::string& run_dir)
    : plan_(std::move(plan)),
      settings_(settings),
      pdo_timeout_(std::chrono::milliseconds(plan_.pdoTimeoutMs)) {
  std::cerr << "hw_bridge: " << describePlan(plan_) << "\n";
  feedback_wait_ns_ = feedbackWaitNs(plan_, settings_);
  master_ = std::make_unique<canopen::CanopenMaster>(plan_, openBuses(plan_, settings_.connect_timeout_ns));
  map_ = makeJointMap(master_->jointNames());
  const std::size_t n = master_->jointCount();
  limit_robot_.assign(kNumJoints, 0.0);
  for (std::size_t b = 0, p = 0; b < plan_.buses.size(); ++b) {
    for (const auto& d : plan_.buses[b].drives) {
      limit_robot_[map_.robot_of_plan[p]] = d.torqueLimitNm;
      scaling_.push_back(d.scaling);
      ++p;
    }
  }
  contact_sensor_.fill(-1);
  for (std::size_t i = 0; i < master_->sensorCount(); ++i) {
    if (master_->sensorType(i) == canopen::SensorType::kImu && imu_index_ < 0)
      imu_index_ = static_cast<int>(i);
    if (master_->sensorType(i) == canopen::SensorType::kForceTorque) {
      const int c = contactOfSensor(master_->sensorName(i));
      if (c < 0) {
        throw std::invalid_argument(
            plan_.sourceFile + ": F/T sensor '" + master_->sensorName(i) +
            "': no contact of that name (expected r_foot_ft, l_foot_ft, r_hand_ft, l_hand_ft)");
      }
      contact_sensor_[c] = static_cast<int>(i);
    }
  }
  if (imu_index_ < 0) throw std::invalid_argument(plan_.sourceFile + ": the bus plan has no IMU");
  tpdo_before_.assign(n, 0);
  qd_used_.assign(n, 0.0);
  pdo_before_.assign(master_->sensorCount(), 0);
  for (std::size_t b = 0; b < master_->busCount(); ++b) {
    const int fd = master_->bus(b).pollFd();
    if (fd < 0) {
      poll_fds_.clear();
      break;
    }
    poll_fds_.push_back(pollfd{fd, POLLIN, 0});
  }
  tau_plan_.assign(n, 0.0);
  tau_sent_robot_.assign(kNumJoints, 0.0);
  if (!run_dir.empty()) openRecording(run_dir + "/recording");
}

void HwBackend::start() {
  try {
    master_->configure();
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("hw_bridge: CAN start-up configuration failed: ") + e.what());
  }
  // Pre-operational heartbeats still queued from the configuration are handled by the master's NMT
  // start handshake (no fault); nothing to drain here.
  master_->start(Clock::now());
  std::cerr << "hw_bridge: " << master_->jointCount() << " drives and " << master_->sensorCount()
            << " sensors configured, started\n";
}

void HwBackend::beginCycle(bridge::BridgeContext& ctx) noexcept {
  now_ = Clock::now();
  master_->poll(now_);
  superviseMaster(ctx);
  // The previous cycle's answer, incomplete at its deadline: published now with the frames that came
  // since, as the state of its own tick: one consistent answer a little late rather than two cycles
  // mixed (mixed states made the balance chain's yaw joints oscillate). Still incomplete: published as
  // it is (a silent device is the PDO timeout's business).
  if (pending_publish_) {
    pending_publish_ = false;
    if (!allAnswered()) ++incomplete_feedback_;
    publish(ctx, ctx.tick() - 1);
  }
}

// The output goes out with SYNC at the start of the cycle; the drives answer SYNC k with their PDOs,
// and the state published for tick k is that answer.
void HwBackend::applyOutput(const bridge::TickOutput& out, bridge::BridgeContext& ctx) noexcept {
  snapshotPdoCounts();
  const std::int64_t sync_ns = monotonicNs();
  sendCommand(out);
  // Bounded from the scheduled cycle start, leaving the rest of the period for publishing and
  // recording (~0.2 ms); a later answer is published at the next cycle's start.
  answered_ = awaitFeedback(ctx.cycleStartNs() + feedback_wait_ns_);
  feedback_ns_ = monotonicNs() - sync_ns;
  // A wait longer than the period (emulation only, see BusPlan::feedbackWaitUs) stretches the cycle:
  // the next one starts now, not as an overrun.
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / plan_.rateHz));
  if (feedback_wait_ns_ > period_ns && monotonicNs() > ctx.cycleStartNs() + period_ns) {
    ctx.restartCycleClock(monotonicNs());
    ++stretched_cycles_;
  }
  if (!answered_ && feedback_complete_) ++late_feedback_;
  superviseMaster(ctx);
  // Nothing is published before every device has reported once: a controller must never see the
  // zeros of a feedback that has not arrived yet. Stopping: no more states (the controllers are not
  // asked to act on them) while the drives get the safe-state output.
  if (feedbackComplete()) {
    if (!out.stopping && answered_) publish(ctx, ctx.tick());
    pending_publish_ = !out.stopping && !answered_;  // then at the next cycle's start
  } else if (!silent_reported_ && ctx.tick() >= kSilentReportTicks) {
    reportSilentDevices(ctx.tick());
  }
  if (recorder_) recordRow(ctx.tick());
}

// The state of `tick`, recorded in bridge.csv with the torque sent to each drive this cycle (N·m, as
// encoded). Real-time safe.
void HwBackend::publish(bridge::BridgeContext& ctx, std::uint64_t tick) noexcept {
  for (std::size_t r = 0; r < kNumJoints; ++r) {
    const std::size_t p = static_cast<std::size_t>(map_.plan_of_robot[r]);
    tau_sent_robot_[r] = scaling_[p].torqueNm(master_->drive(p).lastTargetPermille);
  }
  ctx.publishState(tick, tau_sent_robot_);
}

// The master's feedback in robot order; the F/T frame is the contact frame (z = contact normal).
void HwBackend::readState(bridge::SensorReadout& out) const noexcept {
  const auto& fb = master_->feedback();
  for (std::size_t r = 0; r < kNumJoints; ++r) {
    const std::size_t p = static_cast<std::size_t>(map_.plan_of_robot[r]);
    out.joint_position[r] = fb.position[p];
    out.joint_velocity[r] = fb.velocity[p];
    out.joint_torque[r] = fb.torque[p];
  }
  const auto& s = master_->imu(static_cast<std::size_t>(imu_index_));
  out.imu_orientation = Quat{s.quaternion[1], s.quaternion[2], s.quaternion[3], s.quaternion[0]};
  out.imu_angular_velocity = Vec3{s.gyro[0], s.gyro[1], s.gyro[2]};
  out.imu_linear_acceleration = Vec3{s.accel[0], s.accel[1], s.accel[2]};
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    if (contact_sensor_[c] < 0) {
      out.in_contact[c] = false;
      continue;
    }
    const auto& w = master_->ft(static_cast<std::size_t>(contact_sensor_[c]));
    out.contact_wrench[c] =
        Wrench{Vec3{w.force[0], w.force[1], w.force[2]}, Vec3{w.torque[0], w.torque[1], w.torque[2]}};
    out.in_contact[c] = w.force[2] > settings_.contact_threshold_n;
  }
}

// The drives get the command only when the core armed it; otherwise the plan's safe state (no
// command yet, safe mode, stopping, or a damping request without gains) is the master's own output
// (commandSafeState: nothing latched in the master). A damping request with the sender's gains is
// computed here: -kd*dq within the limits, no damping from a velocity older than the PDO timeout (the
// master's rule). Real-time safe.
void HwBackend::sendCommand(const bridge::TickOutput& out) noexcept {
  sent_reasons_ = out.safe_reasons;  // recorded with this output (a trip later in the cycle is the next's)
  const auto& fb = master_->feedback();
  // The velocity a damping output uses this cycle (recorded as qd_<j>; the feedback is read again
  // after the SYNC).
  for (std::size_t p = 0; p < qd_used_.size(); ++p)
    qd_used_[p] = master_->pdoAge(p, now_) <= pdo_timeout_ ? fb.velocity[p] : 0.0;
  if (out.kind == bridge::TickOutput::Kind::kSafeState) {
    std::fill(tau_plan_.begin(), tau_plan_.end(), 0.0);  // recorded: nothing requested
    last_status_ = master_->commandSafeState(now_);
    return;
  }
  for (std::size_t p = 0; p < tau_plan_.size(); ++p) {
    const std::size_t r = static_cast<std::size_t>(map_.robot_of_plan[p]);
    if (out.kind == bridge::TickOutput::Kind::kCommand) {
      tau_plan_[p] = out.torque[r];  // the master clamps to the drive's limit
    } else {
      const double lim = limit_robot_[r];
      tau_plan_[p] = std::clamp(-out.damping[r] * qd_used_[p], -lim, lim);
    }
  }
  last_status_ = master_->command(tau_plan_, now_);
}

bool HwBackend::rearm() {
  if (master_->state() == canopen::MasterState::kFault && !master_->rearm(Clock::now())) {
    std::cerr << "hw_bridge: re-arm REFUSED: the CAN fault is still present (" << fault_text_.data() << ")\n";
    return false;
  }
  fault_text_[0] = '\0';
  return true;
}

void HwBackend::finish() {
  master_->shutdown();
  if (recorder_) recorder_->sync();
  std::cerr << "hw_bridge: drives disabled, NMT pre-operational\n";
}

}  // namespace toro::hw_bridge
