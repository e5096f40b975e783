// hw_bridge: the robot's CAN buses on the DDS bus (realtime only: hardware cannot be stepped).
//
// Start-up: bus file (`--config FILE`, default hw_bridge/canopen/config/toro_buses.yaml; transport
// socketcan|userspace is in the file), joint coverage and bus-load check (refused above the limit,
// exit 2), one bus endpoint per plan bus, SDO configuration and NMT start of every drive and sensor.
// Then every 1 ms on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME): poll the master, take the newest
// JointCommand, check it (bridge::checkCommand), send torques (or the safe-state output) to the drives
// with SYNC, wait (on the bus sockets) until every drive and sensor has answered that SYNC, at most
// the plan's timing.feedback_wait_us (800; --set feedback_wait_us overrides) after the cycle start, and
// publish that answer as RobotState of the tick (robot joint order, IMU, F/T -> contact wrenches). An
// answer incomplete at that deadline is published, as the state of its tick, at the start of the next
// cycle with the frames that came since (late_feedback=), as it is if still incomplete (the devices
// that did not answer keep their previous value; incomplete=).
//
// Safe mode (sticky, only OP_REARM leaves it): malformed command, command watchdog on the header tick,
// DDS deadline, operator request, no first command within the start-up timeout, and every master
// fault (drive fault, EMCY, heartbeat loss, PDO timeout, bus-off, NMT state) as SAFE_DRIVE_FAULT with
// the master's fault text in the health message. The output in safe mode is the plan's safe state:
// joint damping -kd*dq within the torque limits (the master's own output while it is faulted).
// OP_REARM re-arms the master first and the supervisor only when that succeeds.
//
// Recording (<run_dir>/recording/): hw_bridge.csv, every tick's output to the drives (target torque
// and controlword as encoded by the master); bridge.csv, the published state in sim_bridge's columns;
// bridge_timing.csv, the cycle's timing (sim_bridge's columns + the SYNC -> answer time). SIGINT/SIGTERM:
// safe-state output for `stop_cycles`, then the drives are disabled and put to NMT pre-operational, exit 0.
#include <poll.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

#include "toro/bridge/safety.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/hw_bridge/bus_setup.hpp"
#include "toro/node/runtime.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro_canopen/bus_planner.hpp"
#include "toro_canopen/master.hpp"

namespace {

using namespace toro;
using Clock = std::chrono::steady_clock;

static_assert(bridge::kSafeDriveFault == msg::SAFE_DRIVE_FAULT);
static_assert(bridge::kSafeCommandTimeout == msg::SAFE_COMMAND_TIMEOUT);
static_assert(bridge::kSafeMalformedCommand == msg::SAFE_MALFORMED_COMMAND);

struct HwSettings {
  std::uint64_t realtime_max_lag = 3;                // command watchdog [ticks]
  std::int64_t startup_timeout_ns = 15'000'000'000;  // no first command -> safe mode
  std::int64_t connect_timeout_ns = 30'000'000'000;  // waiting for the buses (emulator start-up)
  std::uint64_t stop_cycles = 50;                    // safe-state output before NMT stop on exit
  double contact_threshold_n = 20.0;                 // F/T normal force above which a contact is "in contact"
  std::int64_t feedback_wait_ns = -1;  // publish by this long after the cycle start; -1: the bus plan's
};

HwSettings settingsFrom(const NodeOptions& o) {
  HwSettings s;
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    auto num = [&](double lo, double hi) { return settingNumber(key, value, lo, hi); };
    if (key == "realtime_max_lag")
      s.realtime_max_lag = static_cast<std::uint64_t>(num(1, 1000));
    else if (key == "startup_timeout_ms")
      s.startup_timeout_ns = static_cast<std::int64_t>(num(1, 600000) * 1e6);
    else if (key == "connect_timeout_ms")
      s.connect_timeout_ns = static_cast<std::int64_t>(num(0, 600000) * 1e6);
    else if (key == "stop_cycles")
      s.stop_cycles = static_cast<std::uint64_t>(num(1, 10000));
    else if (key == "contact_threshold_n")
      s.contact_threshold_n = num(0, 10000);
    else if (key == "feedback_wait_us")
      s.feedback_wait_ns = static_cast<std::int64_t>(num(0, 100000) * 1e3);
    else if (key == "plant")
      continue;  // sim_bridge variable the launcher may pass to every bridge
    else
      throw std::invalid_argument("--set " + key + ": unknown hw_bridge setting");
  }
  return s;
}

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
        if (plan.transport != can::BusConfig::Kind::UserSpace || Clock::now() > deadline) {
          throw std::runtime_error(std::string("hw_bridge: cannot open CAN bus '") + plan.buses[b].name +
                                   "': " + e.what());
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  }
  return buses;
}

class HwBridge {
 public:
  HwBridge(const NodeOptions& o, canopen::BusPlan plan)
      : rt_(o), settings_(settingsFrom(o)), plan_(std::move(plan)) {
    std::cerr << "hw_bridge: " << hw_bridge::describePlan(plan_) << "\n";
    // Before any bus is opened: a stretched cycle is for the emulator only.
    feedback_wait_ns_ = settings_.feedback_wait_ns >= 0
                            ? settings_.feedback_wait_ns
                            : static_cast<std::int64_t>(plan_.feedbackWaitUs) * 1000;
    if (feedback_wait_ns_ > static_cast<std::int64_t>(1e9 / plan_.rateHz)) {
      if (plan_.transport != can::BusConfig::Kind::UserSpace) {
        throw std::invalid_argument(
            plan_.sourceFile + ": timing.feedback_wait_us " + std::to_string(feedback_wait_ns_ / 1000) +
            (settings_.feedback_wait_ns >= 0 ? " (--set feedback_wait_us)" : "") +
            " is longer than the cycle, which stretches it: refused on socketcan (drives in "
            "cyclic synchronous mode need a fixed SYNC period; emulation only)");
      }
      std::cerr
          << "hw_bridge: feedback wait " << feedback_wait_ns_ / 1000
          << " us is longer than the cycle: the cycle stretches until the drives answer (EMULATION ONLY, "
             "never on the robot)\n";
    }
    master_ = std::make_unique<canopen::CanopenMaster>(plan_, openBuses(plan_, settings_.connect_timeout_ns));
    map_ = hw_bridge::makeJointMap(master_->jointNames());
    const std::size_t n = master_->jointCount();
    limit_robot_.assign(kNumJoints, 0.0);
    for (std::size_t b = 0, p = 0; b < plan_.buses.size(); ++b) {
      for (const auto& d : plan_.buses[b].drives) {
        limit_robot_[map_.robot_of_plan[p]] = d.torqueLimitNm;
        scaling_.push_back(d.scaling);
        ++p;
      }
    }
    imu_index_ = -1;
    contact_sensor_.fill(-1);
    for (std::size_t i = 0; i < master_->sensorCount(); ++i) {
      if (master_->sensorType(i) == canopen::SensorType::Imu && imu_index_ < 0)
        imu_index_ = static_cast<int>(i);
      if (master_->sensorType(i) == canopen::SensorType::ForceTorque) {
        const int c = hw_bridge::contactOfSensor(master_->sensorName(i));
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
    tau_robot_.assign(kNumJoints, 0.0);
    cmd_damping_.assign(kNumJoints, 0.0);
    tau_plan_.assign(n, 0.0);
    limits_.num_joints = kNumJoints;
    limits_.max_tick_lag = settings_.realtime_max_lag;
    state_writer_ =
        rt_.participant().makeWriter<msg::RobotState>(dds::topics::kRobotState, rt_.periodicProfile());
    command_reader_ = rt_.participant().makeReader<msg::JointCommand>(dds::topics::kJointCommand,
                                                                      rt_.periodicProfile(), &rt_.notifier());
    node::reserveJointSequences(state_);
    node::reserveJointSequences(command_);
    state_.joint_position().resize(kNumJoints);
    state_.joint_velocity().resize(kNumJoints);
    state_.joint_torque().resize(kNumJoints);
    status_.reserve(320);
    if (!o.run_dir.empty()) openRecording(o.run_dir + "/recording");

    try {
      master_->configure();
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("hw_bridge: CAN start-up configuration failed: ") + e.what());
    }
    // Pre-operational heartbeats still queued from the configuration are handled by the master's
    // NMT start handshake (no fault); nothing to drain here.
    started_ = Clock::now();
    master_->start(started_);
    std::cerr << "hw_bridge: " << n << " drives and " << master_->sensorCount()
              << " sensors configured, started\n";
  }

  int run() {
    const auto& o = rt_.options();
    const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(1e9 / plan_.rateHz));
    std::int64_t next_ns = monotonicNs();
    const std::int64_t start_ns = next_ns;
    start_ns_ = start_ns;
    std::uint64_t stopping = 0;  // cycles of safe-state output left after a stop request
    bool stop_requested = false;
    while (true) {
      next_ns += period_ns;
      // After an overrun, skip the missed ticks instead of bursting them onto the buses: a burst
      // would delay every frame behind it (heartbeats included) by its bus time.
      if (const std::int64_t late = monotonicNs() - next_ns; late > period_ns) {
        next_ns += (late / period_ns) * period_ns;
        ++overruns_;
      }
      timespec ts{static_cast<time_t>(next_ns / 1'000'000'000), static_cast<long>(next_ns % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      const auto t0 = monotonicNs();
      const std::int64_t wake_late_ns = t0 - next_ns;
      const auto now = Clock::now();

      master_->poll(now);
      superviseMaster();
      // The previous cycle's answer, incomplete at its deadline: published now with the frames that
      // came since, as the state of its own tick: one consistent answer a little late rather than
      // two cycles mixed (mixed states made the balance chain's yaw joints oscillate). Still
      // incomplete: published as it is (a silent device is the PDO timeout's business).
      if (pending_publish_) {
        pending_publish_ = false;
        if (!allAnswered()) ++incomplete_feedback_;
        publishState(tick_ - 1);
      }
      drainCommands();
      handleEvents();
      rt_.pollOperatorRequests([this, now](const msg::OperatorRequest& r) { onRequest(r, now); });
      if (ever_commanded_ && tick_ > last_command_tick_ + settings_.realtime_max_lag) {
        if (!(safety_.reasons() & bridge::kSafeCommandTimeout)) ++watchdog_trips_;
        safety_.trip(bridge::kSafeCommandTimeout);
      } else if (!ever_commanded_ && t0 - start_ns > settings_.startup_timeout_ns) {
        safety_.trip(bridge::kSafeStartup);
      }
      if (!stop_requested && (shutdownRequested() || (o.ticks != 0 && tick_ >= o.ticks))) {
        stop_requested = true;
        stopping = settings_.stop_cycles;
        std::cerr << "hw_bridge: stopping at tick " << tick_ << ": safe-state output for " << stopping
                  << " cycles\n";
      }
      // The command goes out with SYNC at the start of the cycle; the drives answer SYNC k with their
      // PDOs, and the state published for tick k is that answer.
      snapshotPdoCounts();
      const std::int64_t sync_ns = monotonicNs();
      sendCommand(now, stop_requested);
      // Bounded from the scheduled cycle start, leaving the rest of the period for publishing and
      // recording (~0.2 ms); a later answer is published at the next cycle's start.
      const bool answered = awaitFeedback(next_ns + feedback_wait_ns_);
      const std::int64_t feedback_ns = monotonicNs() - sync_ns;
      // A wait longer than the period (emulation only, see BusPlan::feedbackWaitUs) stretches the
      // cycle: the next one starts now, not as an overrun.
      if (feedback_wait_ns_ > period_ns && monotonicNs() > next_ns + period_ns) {
        next_ns = monotonicNs() - period_ns;
        ++stretched_cycles_;
      }
      if (!answered && feedback_complete_) ++late_feedback_;
      superviseMaster();
      // Nothing is published before every device has reported once: a controller must never see
      // the zeros of a feedback that has not arrived yet.
      // Stopping (--ticks reached or a signal): no more states, as sim_bridge, while the drives get
      // the safe-state output; the controllers are not asked to act on it.
      if (feedbackComplete()) {
        if (!stop_requested && answered) publishState(tick_);
        pending_publish_ = !stop_requested && !answered;  // then at the next cycle's start
      } else if (!silent_reported_ && tick_ >= kSilentReportTicks)
        reportSilentDevices();
      if (recorder_) recordRow();
      const std::int64_t t1 = monotonicNs();
      rt_.stepStats().record(t1 - t0);
      if (!stop_requested) recordTiming(wake_late_ns, t1 - t0, feedback_ns, answered);  // control cycles only
      ++tick_;
      if (tick_ % 100 == 0) {
        refreshStatus();
        rt_.publishHealth(processState(), safety_.reasons(), tick_, tick_, status_);
      }
      if (stop_requested && --stopping == 0) break;
    }
    master_->shutdown();
    refreshStatus();
    rt_.finish(safety_.safe() ? msg::PROCESS_SAFE : msg::PROCESS_STOPPING, safety_.reasons(), tick_, tick_,
               status_);
    if (recorder_) recorder_->sync();
    if (timing_recorder_) timing_recorder_->sync();
    if (state_recorder_) state_recorder_->sync();
    std::cerr << "hw_bridge: drives disabled, NMT pre-operational; stopped at tick " << tick_ << " ("
              << status_ << ")\n";
    return 0;
  }

 private:
  // PDO counts of every device before the SYNC, so that awaitFeedback() can tell its answers.
  void snapshotPdoCounts() noexcept {
    for (std::size_t p = 0; p < master_->jointCount(); ++p) tpdo_before_[p] = master_->drive(p).tpdoCount;
    for (std::size_t i = 0; i < master_->sensorCount(); ++i)
      pdo_before_[i] = master_->sensorStatus(i).pdoCount;
  }

  bool allAnswered() const noexcept {
    for (std::size_t p = 0; p < master_->jointCount(); ++p) {
      if (master_->drive(p).tpdoCount == tpdo_before_[p]) return false;
    }
    for (std::size_t i = 0; i < master_->sensorCount(); ++i) {
      if (master_->sensorStatus(i).pdoCount == pdo_before_[i]) return false;
    }
    return true;
  }

  // Waits until every drive and sensor has sent a PDO since the SYNC (their answer to it), sleeping on
  // the bus sockets, at most until `deadline_ns` (monotonic). Returns whether all answered. Before,
  // the answers were read only at the next cycle's start, and whether they had arrived by then (bus
  // time ~0.6 ms, plus the emulator's physics step) was a coin toss: the state published was one or
  // two cycles old at random. A PDO of the previous SYNC that arrives after the snapshot counts as an
  // answer (the bus keeps frame order, so only a late one can). Real-time: bounded (deadline and 256
  // polls), no allocation, no exceptions; blocks at most until the deadline.
  bool awaitFeedback(std::int64_t deadline_ns) noexcept {
    for (int guard = 0; guard < 256; ++guard) {  // a wake-up per frame: 32 answers + heartbeats
      master_->poll(Clock::now());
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

  bool feedbackComplete() noexcept {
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

  // Once, when some device has sent no PDO kSilentReportTicks after the start (no RobotState is
  // published until every one has): which ones, with bus, name, node and NMT state. Rare, may print.
  void reportSilentDevices() {
    silent_reported_ = true;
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
                 static_cast<unsigned long long>(tick_), who.c_str());
  }

  msg::ProcessState processState() const { return safety_.safe() ? msg::PROCESS_SAFE : msg::PROCESS_RUNNING; }

  // A latched master fault is a drive fault for the rest of the system. Real-time safe.
  void superviseMaster() noexcept {
    if (master_->nmtStartResends() != nmt_resends_) {
      nmt_resends_ = master_->nmtStartResends();
      std::fprintf(stderr,
                   "hw_bridge: tick %llu: a device stayed pre-operational: NMT start sent again (%llu)\n",
                   static_cast<unsigned long long>(tick_), static_cast<unsigned long long>(nmt_resends_));
    }
    if (master_->state() != canopen::MasterState::Fault) return;
    if (!(safety_.reasons() & bridge::kSafeDriveFault)) {
      describeMasterFault();
      std::fprintf(stderr, "hw_bridge: tick %llu: %s -> safe mode\n", static_cast<unsigned long long>(tick_),
                   fault_text_.data());
    }
    safety_.trip(bridge::kSafeDriveFault);
  }

  void describeMasterFault() noexcept {
    const auto& f = master_->firstFault();
    char reasons[128];
    canopen::describeFaults(f.reasons, reasons, sizeof reasons);
    const char* bus = f.bus >= 0 ? plan_.buses[static_cast<std::size_t>(f.bus)].name.c_str() : "-";
    const char* where = f.joint >= 0    ? master_->jointNames()[static_cast<std::size_t>(f.joint)].c_str()
                        : f.sensor >= 0 ? master_->sensorName(static_cast<std::size_t>(f.sensor)).c_str()
                                        : "bus";
    std::snprintf(fault_text_.data(), fault_text_.size(), "CAN fault: %s (bus %s, %s)", reasons, bus, where);
  }

  // Newest valid command wins; any malformed one trips safe mode and none of it is ever used.
  void drainCommands() noexcept {
    while (command_reader_->take(command_)) {
      const std::uint64_t k = command_.header().tick();
      const auto verdict = bridge::checkCommand(command_.torque(), command_.damping(), k, tick_, limits_);
      if (verdict == bridge::CommandVerdict::StaleTick) {
        // Older than the allowed lag: late, not malformed. Never used; the watchdog on the newest
        // command's tick decides (and is armed only by a command that arrived in time).
        ++late_commands_;
        continue;
      }
      if (verdict != bridge::CommandVerdict::Ok) {
        if (!(safety_.reasons() & bridge::kSafeMalformedCommand)) {
          std::fprintf(stderr,
                       "hw_bridge: malformed JointCommand for tick %llu at tick %llu: %s -> safe mode\n",
                       static_cast<unsigned long long>(k), static_cast<unsigned long long>(tick_),
                       bridge::toString(verdict));
        }
        safety_.trip(bridge::kSafeMalformedCommand);
        ++malformed_commands_;
        continue;
      }
      std::copy(command_.torque().begin(), command_.torque().end(), tau_robot_.begin());
      damping_mode_ = command_.mode() == msg::COMMAND_DAMPING;
      has_cmd_damping_ = !command_.damping().empty();
      if (has_cmd_damping_)
        std::copy(command_.damping().begin(), command_.damping().end(), cmd_damping_.begin());
      last_command_tick_ = k;
      // State -> torque latency (bridge stamp of the RobotState it answers -> arrival). Diagnostics.
      command_latency_ns_ = monotonicNs() - command_.header().bridge_stamp_ns();
      fresh_command_ = true;
      ever_commanded_ = true;
    }
  }

  void handleEvents() noexcept {
    for (dds::EndpointBase* e : rt_.participant().endpoints()) {
      const std::uint32_t ev = e->takeEvents();
      if (e == command_reader_.get() && (ev & dds::kEventDeadlineMissed) && ever_commanded_) {
        if (!(safety_.reasons() & bridge::kSafeDeadlineMissed)) {
          std::fprintf(stderr, "hw_bridge: JointCommand deadline missed -> safe mode\n");
        }
        safety_.trip(bridge::kSafeDeadlineMissed);
      }
    }
  }

  void onRequest(const msg::OperatorRequest& r, Clock::time_point now) {
    if (r.command() == msg::OP_SAFE_MODE) {
      safety_.trip(bridge::kSafeOperator);
      std::cerr << "hw_bridge: operator requested safe mode\n";
    } else if (r.command() == msg::OP_REARM) {
      if (master_->state() == canopen::MasterState::Fault && !master_->rearm(now)) {
        std::cerr << "hw_bridge: re-arm REFUSED: the CAN fault is still present (" << fault_text_.data()
                  << ")\n";
        return;
      }
      // A command older than the re-arm must not restart the watchdog in a tripped state.
      last_command_tick_ = std::max(last_command_tick_, tick_);
      const bool was = safety_.rearm();
      fault_text_[0] = '\0';
      std::cerr << "hw_bridge: re-armed by operator" << (was ? "" : " (was not in safe mode)") << "\n";
    }
  }

  // The drives get the command only when the bridge is armed, a command was ever received and the
  // sender did not ask for damping; otherwise the plan's safe state. Real-time safe.
  // The plan's safe state (no command yet, safe mode, stopping, or a damping request without gains)
  // is the master's own output (commandSafeState: nothing latched in the master). A damping request
  // with the sender's gains is computed here: -kd*dq within the limits, no damping from a velocity
  // older than the PDO timeout (the master's rule).
  void sendCommand(Clock::time_point now, bool stopping) noexcept {
    sent_reasons_ = safety_.reasons();  // recorded with this output (a trip later in the cycle is the next's)
    const auto& fb = master_->feedback();
    // The velocity a damping output uses this cycle (recorded as qd_<j>; the feedback is read again
    // after the SYNC).
    for (std::size_t p = 0; p < qd_used_.size(); ++p)
      qd_used_[p] = master_->pdoAge(p, now) <= pdo_timeout_ ? fb.velocity[p] : 0.0;
    const bool safe_output = stopping || safety_.safe() || !ever_commanded_ || damping_mode_;
    const bool use_sender = damping_mode_ && has_cmd_damping_ && !safety_.safe() && !stopping;
    if (safe_output && !use_sender) {
      for (std::size_t p = 0; p < tau_plan_.size(); ++p) tau_plan_[p] = 0.0;  // recorded: nothing requested
      last_status_ = master_->commandSafeState(now);
      return;
    }
    for (std::size_t p = 0; p < tau_plan_.size(); ++p) {
      const std::size_t r = static_cast<std::size_t>(map_.robot_of_plan[p]);
      if (!safe_output) {
        tau_plan_[p] = tau_robot_[r];  // the master clamps to the drive's limit
      } else {
        const double lim = limit_robot_[r];
        tau_plan_[p] = std::clamp(-cmd_damping_[r] * qd_used_[p], -lim, lim);
      }
    }
    last_status_ = master_->command(tau_plan_, now);
  }

  // RobotState of `tick` (this cycle's, or the previous one's when its answer came late). Real-time safe.
  void publishState(std::uint64_t tick) noexcept {
    const auto& fb = master_->feedback();
    auto& h = state_.header();
    h.tick(tick);
    h.time(static_cast<double>(tick) / plan_.rateHz);
    const std::int64_t stamp = monotonicNs();
    h.bridge_stamp_ns(stamp);
    h.source_stamp_ns(stamp);
    for (std::size_t r = 0; r < kNumJoints; ++r) {
      const std::size_t p = static_cast<std::size_t>(map_.plan_of_robot[r]);
      state_.joint_position()[r] = fb.position[p];
      state_.joint_velocity()[r] = fb.velocity[p];
      state_.joint_torque()[r] = fb.torque[p];
    }
    const auto& s = master_->imu(static_cast<std::size_t>(imu_index_));
    auto& imu = state_.imu();
    imu.orientation().w(s.quaternion[0]);
    imu.orientation().x(s.quaternion[1]);
    imu.orientation().y(s.quaternion[2]);
    imu.orientation().z(s.quaternion[3]);
    imu.angular_velocity().x(s.gyro[0]);
    imu.angular_velocity().y(s.gyro[1]);
    imu.angular_velocity().z(s.gyro[2]);
    imu.linear_acceleration().x(s.accel[0]);
    imu.linear_acceleration().y(s.accel[1]);
    imu.linear_acceleration().z(s.accel[2]);
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      auto& cs = state_.contacts()[c];
      if (contact_sensor_[c] < 0) {
        cs.in_contact(false);
        continue;
      }
      // The F/T frame is the contact frame (z = contact normal).
      const auto& w = master_->ft(static_cast<std::size_t>(contact_sensor_[c]));
      cs.measured_wrench().force().x(w.force[0]);
      cs.measured_wrench().force().y(w.force[1]);
      cs.measured_wrench().force().z(w.force[2]);
      cs.measured_wrench().torque().x(w.torque[0]);
      cs.measured_wrench().torque().y(w.torque[1]);
      cs.measured_wrench().torque().z(w.torque[2]);
      cs.in_contact(w.force[2] > settings_.contact_threshold_n);
    }
    state_.bridge_state(safety_.safe()                                      ? msg::BRIDGE_SAFE
                        : master_->state() == canopen::MasterState::Running ? msg::BRIDGE_RUNNING
                                                                            : msg::BRIDGE_STARTING);
    state_.safe_reason(safety_.reasons());
    state_writer_->write(state_);
    if (state_recorder_) recordState();
  }

  // recording/bridge.csv, sim_bridge's columns without the ground truth (the drive emulator records
  // that, toro_report joins it by tick): tick, time, safe_reason, q_/qd_/tau_measured_<j> as
  // published for the tick, tau_applied_<j> = the torque sent to the drive this cycle (N·m, as
  // encoded), then per contact fx..tz (sensor frame) and <contact>_contact. Only ticks with a
  // published state have a row. Real-time safe (CsvRecorder::record).
  void openStateRecording(const std::string& dir) {
    std::vector<std::string> cols{"tick", "time", "safe_reason"};
    for (const char* group : {"q", "qd", "tau_measured", "tau_applied"}) {
      for (auto j : kJointNames) cols.push_back(std::string(group) + "_" + std::string(j));
    }
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const std::string name(kContactNames[c]);
      for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) cols.push_back(name + "_" + a);
      cols.push_back(name + "_contact");
    }
    state_row_.assign(cols.size(), 0.0);
    state_recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/bridge.csv", cols);
  }

  void recordState() noexcept {
    std::size_t i = 0;
    state_row_[i++] = static_cast<double>(state_.header().tick());
    state_row_[i++] = state_.header().time();
    state_row_[i++] = static_cast<double>(safety_.reasons());
    for (const auto* v : {&state_.joint_position(), &state_.joint_velocity(), &state_.joint_torque()}) {
      for (double x : *v) state_row_[i++] = x;
    }
    for (std::size_t r = 0; r < kNumJoints; ++r) {
      const std::size_t p = static_cast<std::size_t>(map_.plan_of_robot[r]);
      state_row_[i++] = scaling_[p].torqueNm(master_->drive(p).lastTargetPermille);
    }
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const auto& w = state_.contacts()[c].measured_wrench();
      for (double x :
           {w.force().x(), w.force().y(), w.force().z(), w.torque().x(), w.torque().y(), w.torque().z()})
        state_row_[i++] = x;
      state_row_[i++] = state_.contacts()[c].in_contact() ? 1.0 : 0.0;
    }
    state_recorder_->record(state_row_);
  }

  // Columns: tick, time, safe_reason (in force when the output was sent), master_state, master_faults,
  // command_status, then per joint
  // (robot order) tau_requested_<j> (what the bridge passed to the master), tau_sent_<j> (the target
  // torque the master encoded, N·m), cw_<j> (controlword sent), qd_<j> (velocity a damping output
  // uses: the last one, 0 when older than the PDO timeout).
  void openRecording(const std::string& dir) {
    std::filesystem::create_directories(dir);
    std::vector<std::string> cols{"tick",         "time",          "safe_reason",
                                  "master_state", "master_faults", "command_status"};
    for (const char* g : {"tau_requested", "tau_sent", "cw", "qd"}) {
      for (auto j : kJointNames) cols.push_back(std::string(g) + "_" + std::string(j));
    }
    row_.assign(cols.size(), 0.0);
    recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/hw_bridge.csv", cols);
    openStateRecording(dir);
    // Same first seven columns as sim_bridge's bridge_timing.csv (toro_report reads them), then the
    // CAN round trip: feedback_us = SYNC sent -> every PDO answering it read (or the wait ended),
    // feedback_complete = 1 when all answered within feedback_wait_us.
    timing_recorder_ = std::make_unique<recording::CsvRecorder>(
        dir + "/bridge_timing.csv",
        std::vector<std::string>{"tick", "wall_s", "command_tick", "fresh_command", "latency_us",
                                 "wake_late_us", "step_us", "feedback_us", "feedback_complete"},
        1u << 20);
  }

  // One row per cycle of bridge_timing.csv. Real-time safe (CsvRecorder::record).
  void recordTiming(std::int64_t wake_late_ns, std::int64_t step_ns, std::int64_t feedback_ns,
                    bool answered) noexcept {
    if (!timing_recorder_) return;
    const std::array<double, 9> row{static_cast<double>(tick_),
                                    static_cast<double>(monotonicNs() - start_ns_) * 1e-9,
                                    static_cast<double>(last_command_tick_),
                                    fresh_command_ ? 1.0 : 0.0,
                                    fresh_command_ ? static_cast<double>(command_latency_ns_) * 1e-3 : -1.0,
                                    static_cast<double>(wake_late_ns) * 1e-3,
                                    static_cast<double>(step_ns) * 1e-3,
                                    static_cast<double>(feedback_ns) * 1e-3,
                                    answered ? 1.0 : 0.0};
    timing_recorder_->record(row);
    fresh_command_ = false;
  }

  void recordRow() noexcept {
    std::size_t i = 0;
    row_[i++] = static_cast<double>(tick_);
    row_[i++] = static_cast<double>(tick_) / plan_.rateHz;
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

  // Health text, formatted into preallocated storage (no allocation at 10 Hz). The fault text comes
  // first: the health message is bounded and the counters matter less than the cause.
  void refreshStatus() noexcept {
    char buf[320];
    std::snprintf(
        buf, sizeof buf,
        "%s master=%s reasons=%u%s%s malformed=%llu late=%llu watchdog=%llu overruns=%llu late_feedback=%llu "
        "incomplete=%llu stretched=%llu rearms=%u",
        safety_.safe() ? "SAFE" : "running", canopen::toString(master_->state()), safety_.reasons(),
        fault_text_[0] ? " " : "", fault_text_.data(), static_cast<unsigned long long>(malformed_commands_),
        static_cast<unsigned long long>(late_commands_), static_cast<unsigned long long>(watchdog_trips_),
        static_cast<unsigned long long>(overruns_), static_cast<unsigned long long>(late_feedback_),
        static_cast<unsigned long long>(incomplete_feedback_),
        static_cast<unsigned long long>(stretched_cycles_), safety_.rearmCount());
    status_.assign(buf);
  }

  node::Runtime rt_;
  HwSettings settings_;
  canopen::BusPlan plan_;
  std::unique_ptr<canopen::CanopenMaster> master_;
  hw_bridge::JointMap map_;
  std::vector<canopen::JointScaling> scaling_;  // plan order
  std::vector<double> limit_robot_, tau_robot_, cmd_damping_, tau_plan_, row_;
  int imu_index_ = -1;
  std::array<int, kNumContacts> contact_sensor_{};
  std::unique_ptr<dds::Writer<msg::RobotState>> state_writer_;
  std::unique_ptr<dds::Reader<msg::JointCommand>> command_reader_;
  msg::RobotState state_;
  msg::JointCommand command_;
  bridge::CommandLimits limits_;
  bridge::SafetySupervisor safety_;
  std::unique_ptr<recording::CsvRecorder> recorder_, timing_recorder_, state_recorder_;
  std::vector<double> state_row_, qd_used_;
  std::vector<std::uint64_t> tpdo_before_, pdo_before_;
  std::vector<pollfd> poll_fds_;
  std::int64_t start_ns_ = 0, command_latency_ns_ = 0;
  std::uint64_t late_feedback_ = 0, incomplete_feedback_ = 0, stretched_cycles_ = 0;
  bool pending_publish_ = false;
  std::uint32_t sent_reasons_ = 0;
  std::int64_t feedback_wait_ns_ = 0;
  bool fresh_command_ = false;
  canopen::CommandStatus last_status_ = canopen::CommandStatus::NotStarted;
  std::array<char, 160> fault_text_{};
  std::string status_;
  Clock::time_point started_;
  std::uint64_t nmt_resends_ = 0;
  static constexpr std::uint64_t kSilentReportTicks = 2000;
  bool silent_reported_ = false;
  std::chrono::nanoseconds pdo_timeout_{std::chrono::milliseconds(plan_.pdoTimeoutMs)};
  std::uint64_t tick_ = 0, last_command_tick_ = 0, malformed_commands_ = 0, watchdog_trips_ = 0,
                overruns_ = 0, late_commands_ = 0;
  bool ever_commanded_ = false, damping_mode_ = false, has_cmd_damping_ = false, feedback_complete_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("hw_bridge", argc, argv, true, [](const toro::NodeOptions& o) {
    if (o.mode == toro::RunMode::Lockstep) {
      throw std::invalid_argument(
          "--mode lockstep: hw_bridge runs realtime only (hardware cannot be stepped); use --mode realtime");
    }
    toro::canopen::BusPlan plan;
    try {
      plan = toro::hw_bridge::loadPlanForRun(o.config, o.run_dir);
      toro::canopen::checkBusLoad(plan);  // refuses a plan that cannot hold the rate
    } catch (const toro::canopen::BusConfigError& e) {
      throw std::invalid_argument(std::string("hw_bridge: ") + e.what());  // bad bus file: exit code 2
    }
    HwBridge bridge(o, std::move(plan));
    return bridge.run();
  });
}
