#include "toro/bridge/bridge_node.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <thread>

#include "toro/bridge/truth_msg.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/node/convert.hpp"

namespace toro::bridge {

static_assert(kSafeCommandTimeout == msg::SAFE_COMMAND_TIMEOUT);
static_assert(kSafeDeadlineMissed == msg::SAFE_DEADLINE_MISSED);
static_assert(kSafeMalformedCommand == msg::SAFE_MALFORMED_COMMAND);
static_assert(kSafeOperator == msg::SAFE_OPERATOR);
static_assert(kSafeDriveFault == msg::SAFE_DRIVE_FAULT);
static_assert(kSafeStartup == msg::SAFE_STARTUP);

BridgeNode::BridgeNode(const char* name, node::Runtime& runtime, const CoreSettings& settings,
                       BridgeBackend& backend)
    : name_(name), rt_(runtime), backend_(backend), core_(name, settings, backend) {
  if (settings.lockstep && !backend_.stepped()) {
    throw std::invalid_argument(std::string("--mode lockstep: ") + name_ +
                                " runs realtime only (hardware cannot be stepped); use --mode realtime");
  }
  const std::size_t n = backend_.numJoints();
  state_writer_ =
      rt_.participant().makeWriter<msg::RobotState>(dds::topics::kRobotState, rt_.periodicProfile());
  command_reader_ = rt_.participant().makeReader<msg::JointCommand>(dds::topics::kJointCommand,
                                                                    rt_.periodicProfile(), &rt_.notifier());
  if (backend_.hasGroundTruth()) {
    truth_writer_ =
        rt_.participant().makeWriter<msg::GroundTruth>(dds::topics::kGroundTruth, rt_.periodicProfile());
  }
  node::reserveJointSequences(state_);
  node::reserveJointSequences(command_);
  state_.joint_position().resize(n);
  state_.joint_velocity().resize(n);
  state_.joint_torque().resize(n);
  readout_.joint_position.assign(n, 0.0);
  readout_.joint_velocity.assign(n, 0.0);
  readout_.joint_torque.assign(n, 0.0);
  status_.reserve(512);
  period_ns_ = static_cast<std::int64_t>(std::llround(backend_.period() * 1e9));
  if (!rt_.options().run_dir.empty()) openRecording(rt_.options().run_dir + "/recording");
  backend_.start();
}

BridgeNode::~BridgeNode() = default;  // the recorders report their own losses (CsvRecorder::lossSummary)

int BridgeNode::run() {
  const bool lockstep = rt_.options().mode == RunMode::kLockstep;
  start_ns_ = next_ns_ = monotonicNs();
  // bridge_timing.csv's wall_s counts from here: with this line its rows can be set beside other
  // CLOCK_MONOTONIC stamps of the machine (wake_probe's stalls, test/campaigns/realtime_acceptance.py).
  std::fprintf(stderr, "%s: cycle clock starts at CLOCK_MONOTONIC %.6f s (bridge_timing.csv wall_s = 0)\n",
               name_, static_cast<double>(start_ns_) * 1e-9);
  if (lockstep && backend_.stepped()) {
    // The first state waits (within the start-up timeout) until the state has a reader and the command a
    // writer: published before that, the answer to tick 0 went to a JointCommand reader its writer had not
    // matched yet (best effort: lost), and the resend 100 ms later made every stage answer tick 0 twice.
    const std::int64_t give_up = start_ns_ + core_.settings().startup_timeout_ns;
    while ((state_writer_->matched() == 0 || command_reader_->matched() == 0) && monotonicNs() < give_up &&
           !shutdownRequested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    publishState(core_.tick());  // realtime: at the first cycle's start
  }
  core_.startWaiting(lockstep ? start_ns_ : monotonicNs());
  if (lockstep) {
    // The lockstep cycle runs where the command arrives (Fast DDS's receive thread: one wake-up per
    // command, not two); this thread runs it too every 5 ms, for the resends, the command timeout and the
    // stop, never at the same time (dds::Notifier::exclusive).
    rt_.notifier().runInPlace([this] { iterate(monotonicNs()); });
    while (!finished_) {
      rt_.notifier().waitFor(std::chrono::milliseconds(5));
      rt_.notifier().exclusive([this] { iterate(monotonicNs()); });
    }
    rt_.notifier().stopInPlace();
  } else {
    while (!finished_) {
      sleepUntilNextCycle(period_ns_);
      iterate(monotonicNs());
    }
  }
  backend_.finish();
  publishHealth(true);
  if (recorder_) recorder_->sync();
  if (timing_recorder_) timing_recorder_->sync();
  std::fprintf(stderr, "%s: stopped at tick %llu (%s)\n", name_,
               static_cast<unsigned long long>(core_.tick()), status_.c_str());
  return 0;
}

void BridgeNode::iterate(std::int64_t wake_ns) noexcept {
  if (finished_) return;
  const auto& o = rt_.options();
  const bool lockstep = o.mode == RunMode::kLockstep;
  if (!stop_requested_ && (shutdownRequested() || (o.ticks != 0 && core_.tick() >= o.ticks))) {
    stop_requested_ = true;
    stopping_ = backend_.stopCycles();
    if (stopping_ == 0) {
      finished_ = true;
      return;
    }
    std::fprintf(stderr, "%s: stopping at tick %llu: safe output for %llu cycles\n", name_,
                 static_cast<unsigned long long>(core_.tick()), static_cast<unsigned long long>(stopping_));
  }
  if (lockstep) next_ns_ = wake_ns;
  // Realtime, a simulator: the state of this tick was computed by the previous cycle's step; it goes out
  // at the cycle's start, as a robot's sensors are read at the cycle's start, so that the chain has the
  // whole period for its command (applied at the next cycle: one tick from state to torque, as on the
  // robot), not the period minus the physics step.
  if (!lockstep && backend_.stepped() && !stop_requested_) publishState(core_.tick());
  backend_.beginCycle(*this);
  have_command_ |= drainCommands();
  handleEvents();
  rt_.pollOperatorRequests([this](const msg::OperatorRequest& r) { onRequest(r); });
  if (decide(have_command_, monotonicNs())) {
    runCycle(wake_ns);
    // Lockstep with a command delay, the core covers the ticks up to the delay with the first command: run
    // such a tick now rather than at the next command, which answers its state (at most once: the core
    // advances without a new command only on those ticks; the wait has just restarted, so no resend or
    // timeout can come of asking).
    if (lockstep && decide(false, monotonicNs())) runCycle(wake_ns);
  }
  if (rt_.healthDue()) publishHealth(false);
  if (stop_requested_ && --stopping_ == 0) finished_ = true;
}

void BridgeNode::runCycle(std::int64_t wake_ns) noexcept {
  const auto& o = rt_.options();
  const bool lockstep = o.mode == RunMode::kLockstep;
  const bool delayed = lockstep && core_.settings().lockstep_command_delay > 0;
  const auto publishing = [&] {
    return lockstep && backend_.stepped() && (o.ticks == 0 || core_.tick() < o.ticks);
  };
  // Lockstep with a command delay, the tick's state goes out before its step (tick 0's went out in run()),
  // so that the chain computes its command while the plant steps with the previous one.
  if (delayed && core_.tick() > 0 && publishing()) publishState(core_.tick());
  // Step time: the back-end's cycle in lockstep; realtime, the whole cycle from the wake-up.
  const std::int64_t t0 = lockstep ? monotonicNs() : wake_ns;
  const std::int64_t c0 = rt_.stepStats().cpuStart();
  core_.cycle(stop_requested_, *this);
  const std::int64_t t1 = monotonicNs();
  rt_.stepStats().record(t1 - t0, StepStats::cpuSince(c0));
  if (!stop_requested_) recordTiming(lockstep ? 0 : wake_ns - next_ns_, t1 - t0);  // control cycles only
  core_.advance();
  if (!delayed && publishing()) publishState(core_.tick());
  core_.startWaiting(monotonicNs());
  have_command_ = false;
}

bool BridgeNode::decide(bool have_command, std::int64_t now) noexcept {
  if (rt_.options().mode == RunMode::kRealtime) {
    core_.realtimeWatchdog(now - start_ns_);
    return true;
  }
  switch (core_.lockstepStep(have_command, now)) {
    case LockstepAction::kAdvance:
      return true;
    case LockstepAction::kResend:
      resendState();
      return false;  // same tick again
    case LockstepAction::kWait:
      return false;
  }
  return false;
}

void BridgeNode::sleepUntilNextCycle(std::int64_t period_ns) noexcept {
  bool skipped = false;
  next_ns_ = nextCycleStart(next_ns_, monotonicNs(), period_ns, backend_.skipsMissedCycles(), &skipped);
  overruns_ += skipped ? 1 : 0;
  const timespec ts{static_cast<time_t>(next_ns_ / 1'000'000'000),
                    static_cast<long>(next_ns_ % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

void BridgeNode::restartCycleClock(std::int64_t now_ns) noexcept {
  next_ns_ = now_ns - period_ns_;
}

// Takes every pending command (newest valid one wins; lockstep: the one for the current tick). Returns
// whether a valid one was taken. Real-time safe: the sample is preallocated, the views copy nothing.
bool BridgeNode::drainCommands() noexcept {
  bool taken = false;
  std::int64_t received_realtime_ns = 0;
  // Fast DDS stamps the reception on CLOCK_REALTIME: mapped onto CLOCK_MONOTONIC with the clocks' offset
  // at this drain (the two drift apart by far less than a microsecond per cycle).
  const std::int64_t realtime_offset = clockNs(CLOCK_REALTIME) - monotonicNs();
  while (command_reader_->take(command_, &received_realtime_ns)) {
    const std::int64_t now = monotonicNs();
    const std::int64_t arrival = received_realtime_ns - realtime_offset;
    const CommandView view{command_.torque(),
                           command_.damping(),
                           command_.header().tick(),
                           command_.mode() == msg::COMMAND_DAMPING,
                           command_.header().bridge_stamp_ns(),
                           received_realtime_ns > 0 ? arrival : 0};
    taken |= core_.offer(view, now) == Intake::kApplied;
  }
  return taken;
}

void BridgeNode::handleEvents() noexcept {
  for (dds::EndpointBase* e : rt_.participant().endpoints()) {
    const std::uint32_t ev = e->takeEvents();
    if (e == command_reader_.get() && (ev & dds::kEventDeadlineMissed)) core_.deadlineMissed();
  }
}

void BridgeNode::onRequest(const msg::OperatorRequest& r) {
  if (r.command() == msg::OP_SAFE_MODE) {
    core_.requestSafeMode();
  } else if (r.command() == msg::OP_REARM) {
    core_.requestRearm();
  } else if (r.command() == msg::OP_PUSH) {
    const Vec3 f{r.force().x(), r.force().y(), r.force().z()};
    const bool ok = backend_.push(r.body().to_string(), f, r.duration());
    std::fprintf(stderr, "%s: push on '%s' [%g, %g, %g] N for %g s %s\n", name_, r.body().to_string().c_str(),
                 f.x, f.y, f.z, r.duration(), ok ? "started" : "REJECTED (unknown body or bad values)");
  }
}

// RobotState of `tick` from the back-end's readout, and a simulator's ground truth of the same tick.
// Real-time safe (sequences sized at start-up).
void BridgeNode::publishState(std::uint64_t tick, std::span<const double> record_applied) noexcept {
  backend_.readState(readout_);
  auto& h = state_.header();
  h.tick(tick);
  h.time(backend_.stateTime(tick));
  const std::int64_t stamp = monotonicNs();
  h.bridge_stamp_ns(stamp);
  h.source_stamp_ns(stamp);
  std::copy(readout_.joint_position.begin(), readout_.joint_position.end(), state_.joint_position().begin());
  std::copy(readout_.joint_velocity.begin(), readout_.joint_velocity.end(), state_.joint_velocity().begin());
  std::copy(readout_.joint_torque.begin(), readout_.joint_torque.end(), state_.joint_torque().begin());
  auto& imu = state_.imu();
  node::set(imu.orientation(), readout_.imu_orientation);
  node::set(imu.angular_velocity(), readout_.imu_angular_velocity);
  node::set(imu.linear_acceleration(), readout_.imu_linear_acceleration);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    auto& s = state_.contacts()[c];
    node::set(s.measured_wrench().force(), readout_.contact_wrench[c].force);
    node::set(s.measured_wrench().torque(), readout_.contact_wrench[c].torque);
    s.in_contact(readout_.in_contact[c]);
  }
  const bool safe = core_.safety().safe();
  state_.bridge_state(safe               ? msg::BRIDGE_SAFE
                      : backend_.ready() ? msg::BRIDGE_RUNNING
                                         : msg::BRIDGE_STARTING);
  state_.safe_reason(core_.safety().reasons());
  // The truth has a reader only in the estimator's truth mode (and a tool such as toro_topic); bridge.csv
  // records it in any case, and with no reader it is not even written (a volatile sample written to
  // nobody reaches no later reader either). Lockstep, the state goes first: it starts the chain, and
  // truth mode waits for the truth of its tick. Realtime, the truth goes first, so that truth mode, which
  // takes what has arrived, never takes the previous tick's truth.
  const bool truth_first = rt_.options().mode == RunMode::kRealtime;
  if (!truth_first) state_writer_->write(state_);
  if (truth_writer_ && truth_writer_->matched() > 0) {
    backend_.readGroundTruth(truth_);
    truth_msg_.header() = state_.header();
    fillGroundTruth(truth_, truth_msg_);
    truth_writer_->write(truth_msg_);
  }
  if (truth_first) state_writer_->write(state_);
  if (!record_applied.empty()) recordRow(tick, h.time(), readout_, record_applied, {});
}

void BridgeNode::resendState() noexcept {
  const std::int64_t stamp = monotonicNs();
  state_.header().bridge_stamp_ns(stamp);
  state_.header().source_stamp_ns(stamp);
  state_writer_->write(state_);
  if (truth_writer_ && truth_writer_->matched() > 0) {
    truth_msg_.header() = state_.header();
    truth_writer_->write(truth_msg_);
  }
}

void BridgeNode::recordState(double time, const SensorReadout& state, std::span<const double> applied,
                             std::span<const double> extras) noexcept {
  recordRow(core_.tick(), time, state, applied, extras);
}

// Recording: bridge.csv, one row per tick: tick, time, safe_reason, q_/qd_/tau_measured_<j> of the
// state, tau_applied_<j> the torque applied during the cycle, per contact fx..tz and <contact>_contact,
// then the back-end's columns (a simulator's ground truth). Wall-clock figures live in
// bridge_timing.csv, so that bridge.csv stays bit-reproducible in lockstep. Columns are documented in
// README.md ("Run folder").
void BridgeNode::openRecording(const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> cols{"tick", "time", "safe_reason"};
  const std::size_t n = backend_.numJoints();
  for (const char* group : {"q", "qd", "tau_measured", "tau_applied"}) {
    for (std::size_t i = 0; i < n; ++i)
      cols.push_back(std::string(group) + "_" + std::string(kJointNames[i]));
  }
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const std::string name(kContactNames[c]);
    for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) cols.push_back(name + "_" + a);
    cols.push_back(name + "_contact");
  }
  backend_.appendRecordingColumns(cols);
  row_.assign(cols.size(), 0.0);
  recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/bridge.csv", cols);
  // tick, monotonic seconds since the start, the tick of the command applied during the cycle, whether
  // it arrived since the previous cycle (0 = a missed tick in realtime), its state -> torque latency
  // [us] (to the bridge taking it; -1 when not fresh), how late the realtime loop woke [us], the step
  // time [us], its state -> arrival latency [us] (to the transport's delivery; -1 when not fresh or
  // unknown); then the back-end's columns (toro_report reads the first eight by name).
  std::vector<std::string> timing{"tick",       "wall_s",       "command_tick", "fresh_command",
                                  "latency_us", "wake_late_us", "step_us",      "arrival_us"};
  backend_.appendTimingColumns(timing);
  timing_row_.assign(timing.size(), 0.0);
  timing_recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/bridge_timing.csv", timing, 1u << 20);
}

// Real-time safe (CsvRecorder::record, row preallocated).
void BridgeNode::recordRow(std::uint64_t tick, double time, const SensorReadout& state,
                           std::span<const double> applied, std::span<const double> extras) noexcept {
  if (!recorder_) return;
  std::size_t i = 0;
  row_[i++] = static_cast<double>(tick);
  row_[i++] = time;
  row_[i++] = static_cast<double>(core_.safety().reasons());
  for (const auto* v : {&state.joint_position, &state.joint_velocity, &state.joint_torque}) {
    for (double x : *v) row_[i++] = x;
  }
  for (double x : applied) row_[i++] = x;
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const auto& w = state.contact_wrench[c];
    for (double x : {w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z}) row_[i++] = x;
    row_[i++] = state.in_contact[c] ? 1.0 : 0.0;
  }
  for (double x : extras) row_[i++] = x;
  recorder_->record(row_);
}

// One row per control cycle of bridge_timing.csv. Real-time safe (CsvRecorder::record).
void BridgeNode::recordTiming(std::int64_t wake_late_ns, std::int64_t step_ns) noexcept {
  if (!timing_recorder_) return;
  const bool fresh = core_.freshCommand();
  timing_row_[0] = static_cast<double>(core_.tick());
  timing_row_[1] = static_cast<double>(monotonicNs() - start_ns_) * 1e-9;
  timing_row_[2] = static_cast<double>(core_.lastCommandTick());
  timing_row_[3] = fresh ? 1.0 : 0.0;
  timing_row_[4] = fresh ? static_cast<double>(core_.commandLatencyNs()) * 1e-3 : -1.0;
  timing_row_[5] = static_cast<double>(wake_late_ns) * 1e-3;
  timing_row_[6] = static_cast<double>(step_ns) * 1e-3;
  const std::int64_t arrival = core_.commandArrivalNs();
  timing_row_[7] = fresh && arrival >= 0 ? static_cast<double>(arrival) * 1e-3 : -1.0;
  backend_.writeTimingExtras(std::span<double>(timing_row_).subspan(8));
  timing_recorder_->record(timing_row_);
}

// Health at 10 Hz, the text formatted into preallocated storage (no allocation).
void BridgeNode::publishHealth(bool final_report) {
  char buf[512];
  core_.formatStatus(buf, sizeof buf, overruns_);
  status_.assign(buf);
  const bool safe = core_.safety().safe();
  const std::uint32_t reasons = core_.safety().reasons();
  const std::uint64_t tick = core_.tick();
  if (final_report) {
    rt_.finish(safe ? msg::PROCESS_SAFE : msg::PROCESS_STOPPING, reasons, tick, tick, status_);
  } else {
    rt_.publishHealth(safe ? msg::PROCESS_SAFE : msg::PROCESS_RUNNING, reasons, tick, tick, status_);
  }
}

}  // namespace toro::bridge
