// sim_bridge: the simulated robot on the DDS bus.
//
// Lockstep (default): publishes RobotState(k), waits for JointCommand(k), applies it, steps, publishes
// RobotState(k+1). While waiting it re-publishes RobotState(k) every resend period, so that stages that
// joined late (or were restarted) pick the tick up; stages answer a repeated tick with their last output.
// If no valid command arrives within the command timeout (start-up timeout for the first), the bridge
// enters safe mode and steps with damping torques. Realtime: ticks on the wall clock at 1 kHz and applies
// the newest valid command; an application watchdog on the command's header tick trips safe mode when it
// lags more than the allowed number of ticks, faster than the DDS deadline (kept as a backstop).
//
// Safe mode is sticky: only an OP_REARM operator request leaves it. Nothing malformed is ever applied.
//
// Plant: the Bullet world of the scenario (`--scenario NAME_OR_FILE`, physics from `--config FILE`, default
// sim_bridge/config/physics.yaml). `--set plant=placeholder` steps the PLACEHOLDER joint plant instead
// (no Bullet, for tests of the DDS plumbing only).
//
// Campaign knobs on the simulated world (sim::WorldOverrides; Bullet plant only; the defaults, which the
// deploy profile always passes, change nothing): start_com_dx=M (start CoM x target shift before the IK),
// mass_scale=S and com_offset=DX,DY,DZ (the simulated robot's inertial parameters; the controllers keep
// the URDF's), friction=MU|scenario (ground), sensor_noise=S|config (S x the reference noise level).
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "toro/bridge/safety.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/runtime.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/sim/bullet_world_plant.hpp"
#include "toro/sim/placeholder_plant.hpp"
#include "toro/sim/truth_columns.hpp"
#include "toro/sim/truth_msg.hpp"

namespace {

using namespace toro;
using std::chrono::milliseconds;

static_assert(bridge::kSafeCommandTimeout == msg::SAFE_COMMAND_TIMEOUT);
static_assert(bridge::kSafeDeadlineMissed == msg::SAFE_DEADLINE_MISSED);
static_assert(bridge::kSafeMalformedCommand == msg::SAFE_MALFORMED_COMMAND);
static_assert(bridge::kSafeOperator == msg::SAFE_OPERATOR);
static_assert(bridge::kSafeStartup == msg::SAFE_STARTUP);

// A push scheduled on the simulation clock (--set push=...): deterministic in lockstep, unlike OP_PUSH,
// whose arrival tick depends on the process timing.
struct ScheduledPush {
  double start_s = 0.0;
  Vec3 force{};
  double duration_s = 0.0;
  std::string body = "pelvis";
  bool done = false;
};

// --set push=T:FX,FY,FZ:DUR[:BODY][;T:...]  (start [s] of simulation time, world force [N], duration [s],
// frame, default pelvis), or push=none.
ScheduledPush parsePush(const std::string& value) {
  const std::string what = "--set push=" + value + ": ";
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= value.size(); ++i) {
    if (i == value.size() || value[i] == ':') {
      parts.push_back(value.substr(start, i - start));
      start = i + 1;
    }
  }
  if (parts.size() != 3 && parts.size() != 4) {
    throw std::invalid_argument(what + "expected START_S:FX,FY,FZ:DURATION_S[:BODY]");
  }
  auto number = [&](const std::string& text, const char* name) {
    const std::optional<double> v = parseFiniteNumber(text);
    if (!v) throw std::invalid_argument(what + name + " '" + text + "' is not a finite number");
    return *v;
  };
  ScheduledPush p;
  p.start_s = number(parts[0], "start");
  double f[3];
  std::size_t b = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t e = k < 2 ? parts[1].find(',', b) : parts[1].size();
    if (e == std::string::npos) throw std::invalid_argument(what + "force needs three components FX,FY,FZ");
    f[k] = number(parts[1].substr(b, e - b), "force component");
    b = e + 1;
  }
  if (b <= parts[1].size())
    throw std::invalid_argument(what + "force needs exactly three components FX,FY,FZ");
  p.force = Vec3{f[0], f[1], f[2]};
  p.duration_s = number(parts[2], "duration");
  if (p.start_s < 0 || p.duration_s <= 0 || p.duration_s > 60) {
    throw std::invalid_argument(what + "start must be >= 0 s and duration in (0, 60] s");
  }
  if (parts.size() == 4) p.body = parts[3];
  return p;
}

// ---- campaign knobs on the simulated world (--set start_com_dx= mass_scale= com_offset= friction=
// sensor_noise=) ----

bool isWorldOverrideKey(const std::string& key) {
  return key == "start_com_dx" || key == "mass_scale" || key == "com_offset" || key == "friction" ||
         key == "sensor_noise";
}

std::string formatNumber(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// `value` as a finite number in [lo, hi]; the message names the key, the value and the range.
double worldNumber(const std::string& key, const std::string& value, double lo, double hi,
                   const std::string& what, const std::string& keyword = "") {
  const std::optional<double> v = parseFiniteNumber(value);
  if (!v || !(*v >= lo && *v <= hi)) {
    std::ostringstream os;
    os << "--set " << key << "=" << value << ": expected ";
    if (!keyword.empty()) os << "'" << keyword << "' or ";
    os << what << " in [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return *v;
}

using Override = sim::WorldOverrides;

// Parses the world knobs among the --set settings; `given` receives the keys set to non-default values.
sim::WorldOverrides worldOverridesFrom(const NodeOptions& o, std::vector<std::string>& given) {
  sim::WorldOverrides w;
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (!isWorldOverrideKey(key)) continue;
    if (key == "start_com_dx") {
      w.start_com_dx =
          worldNumber(key, value, -Override::kStartComDxMax, Override::kStartComDxMax, "a CoM x offset [m]");
    } else if (key == "mass_scale") {
      w.mass_scale =
          worldNumber(key, value, Override::kMassScaleMin, Override::kMassScaleMax, "a mass factor");
    } else if (key == "com_offset") {
      std::vector<std::string> parts;
      std::size_t b = 0;
      for (std::size_t i = 0; i <= value.size(); ++i) {
        if (i == value.size() || value[i] == ',') {
          parts.push_back(value.substr(b, i - b));
          b = i + 1;
        }
      }
      std::ostringstream range_text;
      range_text << "[" << -Override::kComOffsetMax << ", " << Override::kComOffsetMax << "] m";
      const std::string range = range_text.str();
      if (parts.size() != 3)
        throw std::invalid_argument("--set com_offset=" + value +
                                    ": expected DX,DY,DZ (three numbers, each in " + range + ")");
      for (int k = 0; k < 3; ++k) {
        const std::optional<double> v = parseFiniteNumber(parts[static_cast<std::size_t>(k)]);
        if (!v || !(std::abs(*v) <= Override::kComOffsetMax)) {
          throw std::invalid_argument("--set com_offset=" + value + ": component " +
                                      std::string(1, "xyz"[k]) + " '" + parts[static_cast<std::size_t>(k)] +
                                      "' is not a finite number in " + range);
        }
        w.com_offset(k) = *v;
      }
    } else if (key == "friction") {
      if (value != "scenario")
        w.ground_friction = worldNumber(key, value, Override::kFrictionMin, Override::kFrictionMax,
                                        "a ground friction coefficient", "scenario");
    } else if (key == "sensor_noise") {
      if (value != "config")
        w.sensor_noise_scale = worldNumber(key, value, 0.0, Override::kSensorNoiseScaleMax,
                                           "a factor of the reference noise level", "config");
    }
  }
  // Keys whose value changes the world (for the placeholder plant's refusal).
  const sim::WorldOverrides d;
  if (w.start_com_dx != d.start_com_dx) given.push_back("start_com_dx");
  if (w.mass_scale != d.mass_scale) given.push_back("mass_scale");
  if (w.com_offset != d.com_offset) given.push_back("com_offset");
  if (w.ground_friction) given.push_back("friction");
  if (w.sensor_noise_scale) given.push_back("sensor_noise");
  return w;
}

struct BridgeSettings {
  std::int64_t resend_ns = 100'000'000;           // lockstep: re-publish the waiting tick
  std::int64_t command_timeout_ns = 500'000'000;  // lockstep: no command for the tick -> safe mode
  std::int64_t startup_timeout_ns =
      15'000'000'000;                  // no first command -> safe mode (reader timer not started)
  std::uint64_t realtime_max_lag = 3;  // realtime watchdog [ticks]
  double safe_damping = 20.0;          // [N m s/rad]
  std::vector<ScheduledPush> pushes;   // in start order
};

BridgeSettings settingsFrom(const NodeOptions& o) {
  BridgeSettings s;
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    auto num = [&](double lo, double hi) { return settingNumber(key, value, lo, hi); };
    if (key == "command_timeout_ms")
      s.command_timeout_ns = static_cast<std::int64_t>(num(1, 60000) * 1e6);
    else if (key == "startup_timeout_ms")
      s.startup_timeout_ns = static_cast<std::int64_t>(num(1, 600000) * 1e6);
    else if (key == "resend_ms")
      s.resend_ns = static_cast<std::int64_t>(num(1, 10000) * 1e6);
    else if (key == "realtime_max_lag")
      s.realtime_max_lag = static_cast<std::uint64_t>(num(1, 1000));
    else if (key == "safe_damping")
      s.safe_damping = num(0, 200);
    else if (isWorldOverrideKey(key))
      continue;  // the plant's (worldOverridesFrom)
    else if (key == "push") {
      // "none", or pushes separated by ';' (the deploy profile always passes the variable).
      if (value == "none") continue;
      std::size_t b = 0;
      for (std::size_t i = 0; i <= value.size(); ++i) {
        if (i == value.size() || value[i] == ';') {
          s.pushes.push_back(parsePush(value.substr(b, i - b)));
          b = i + 1;
        }
      }
    } else if (key == "plant") {
      if (value != "bullet" && value != "placeholder") {
        throw std::invalid_argument("--set plant=" + value + ": expected bullet or placeholder");
      }
    } else
      throw std::invalid_argument("--set " + key + ": unknown sim_bridge setting");
  }
  std::stable_sort(s.pushes.begin(), s.pushes.end(),
                   [](const ScheduledPush& a, const ScheduledPush& b) { return a.start_s < b.start_s; });
  return s;
}

class SimBridge {
 public:
  SimBridge(const NodeOptions& o, std::unique_ptr<sim::Plant> plant)
      : rt_(o), settings_(settingsFrom(o)), plant_(std::move(plant)) {
    const std::size_t n = plant_->numJoints();
    state_writer_ =
        rt_.participant().makeWriter<msg::RobotState>(dds::topics::kRobotState, rt_.periodicProfile());
    command_reader_ = rt_.participant().makeReader<msg::JointCommand>(dds::topics::kJointCommand,
                                                                      rt_.periodicProfile(), &rt_.notifier());
    node::reserveJointSequences(state_);
    node::reserveJointSequences(command_);
    plant_->sizeReadout(readout_);
    torque_.assign(n, 0.0);
    applied_.assign(n, 0.0);
    damping_.assign(n, settings_.safe_damping);
    limits_.num_joints = n;
    limits_.max_tick_lag = o.mode == RunMode::Lockstep ? 0 : settings_.realtime_max_lag;
    if (plant_->hasGroundTruth()) {
      truth_writer_ =
          rt_.participant().makeWriter<msg::GroundTruth>(dds::topics::kGroundTruth, rt_.periodicProfile());
    }
    for (const auto& p : settings_.pushes) {
      // A zero push of no duration only checks that the plant can push this frame.
      if (!plant_->startPush(p.body, Vec3{0.0, 0.0, 0.0}, 0.0)) {
        throw std::invalid_argument("--set push: the plant cannot push frame '" + p.body +
                                    "' (no such robot frame, or the placeholder plant)");
      }
    }
    if (!o.run_dir.empty()) openRecording(o.run_dir + "/recording");
    std::cerr << "sim_bridge: " << plant_->describe() << "; mode " << toString(o.mode) << ", domain "
              << o.domain << "\n";
  }

  ~SimBridge() {
    if (recorder_ && recorder_->droppedRows() > 0) {
      std::cerr << "sim_bridge: recording dropped " << recorder_->droppedRows() << " rows (disk too slow)\n";
    }
  }

  int run() {
    const auto& o = rt_.options();
    publishState();
    std::int64_t waiting_since = monotonicNs(), last_send = waiting_since;
    std::int64_t next_tick_ns = monotonicNs();
    bool have_command_for_tick = false;
    while (!shutdownRequested() && (o.ticks == 0 || tick_ < o.ticks)) {
      if (o.mode == RunMode::Lockstep) {
        rt_.notifier().waitFor(milliseconds(5));
      } else {
        next_tick_ns += static_cast<std::int64_t>(plant_->period() * 1e9);
        timespec ts{static_cast<time_t>(next_tick_ns / 1'000'000'000),
                    static_cast<long>(next_tick_ns % 1'000'000'000)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      }
      have_command_for_tick |= drainCommands();
      handleEvents();
      rt_.pollOperatorRequests([this](const msg::OperatorRequest& r) { onRequest(r); });
      const std::int64_t now = monotonicNs();

      bool advance = false;
      if (o.mode == RunMode::Lockstep) {
        const std::int64_t timeout =
            ever_commanded_ ? settings_.command_timeout_ns : settings_.startup_timeout_ns;
        if (have_command_for_tick) {
          advance = true;
        } else if (now - waiting_since > timeout) {
          safety_.trip(ever_commanded_ ? bridge::kSafeCommandTimeout : bridge::kSafeStartup);
          ++watchdog_trips_;
          advance = true;
        } else if (now - last_send > settings_.resend_ns) {
          publishState();  // same tick again
          last_send = now;
        }
      } else {
        // Realtime watchdog on the newest command's tick.
        if (ever_commanded_ && tick_ > last_command_tick_ + settings_.realtime_max_lag) {
          if (!safety_.safe()) ++watchdog_trips_;
          safety_.trip(bridge::kSafeCommandTimeout);
        } else if (!ever_commanded_ && now - start_ns_ > settings_.startup_timeout_ns) {
          safety_.trip(bridge::kSafeStartup);
        }
        advance = true;
      }

      if (advance) {
        const auto t0 = monotonicNs();
        applyAndStep();
        ++tick_;
        const auto t1 = monotonicNs();
        rt_.stepStats().record(t1 - t0);
        recordTiming(o.mode == RunMode::Realtime ? t0 - next_tick_ns : 0, t1 - t0);
        if (o.ticks == 0 || tick_ < o.ticks) publishState();
        waiting_since = last_send = monotonicNs();
        have_command_for_tick = false;
      }
      if (rt_.healthDue()) {  // status() formats a string: only at the 10 Hz health rate
        rt_.publishHealth(safety_.safe() ? msg::PROCESS_SAFE : msg::PROCESS_RUNNING, safety_.reasons(), tick_,
                          tick_, status());
      }
    }
    rt_.finish(safety_.safe() ? msg::PROCESS_SAFE : msg::PROCESS_STOPPING, safety_.reasons(), tick_, tick_,
               status());
    std::cerr << "sim_bridge: stopped at tick " << tick_ << " (" << status() << ")\n";
    return 0;
  }

 private:
  // Takes every pending command; keeps the valid one for the current tick (lockstep) or the newest valid
  // one (realtime). Any malformed command trips safe mode and is never applied.
  bool drainCommands() {
    bool ready = false;
    while (command_reader_->take(command_)) {
      const std::uint64_t k = command_.header().tick();
      if (rt_.options().mode == RunMode::Lockstep && k < tick_) {
        ++late_commands_;  // a late answer to a tick that already timed out: ignored, counted
        continue;
      }
      const auto verdict = bridge::checkCommand(command_.torque(), command_.damping(), k, tick_, limits_);
      if (verdict == bridge::CommandVerdict::StaleTick) {
        // Realtime: a command older than the allowed lag is late, not malformed. It is never applied; if
        // no fresh command follows, the watchdog on the newest command's tick trips COMMAND_TIMEOUT.
        ++late_commands_;
        continue;
      }
      if (verdict != bridge::CommandVerdict::Ok) {
        if (!(safety_.reasons() & bridge::kSafeMalformedCommand)) {
          std::cerr << "sim_bridge: malformed JointCommand for tick " << k << " at tick " << tick_ << ": "
                    << bridge::toString(verdict) << " -> safe mode\n";
        }
        safety_.trip(bridge::kSafeMalformedCommand);
        ++malformed_commands_;
        continue;
      }
      std::copy(command_.torque().begin(), command_.torque().end(), torque_.begin());
      use_damping_mode_ = command_.mode() == msg::COMMAND_DAMPING;
      if (!command_.damping().empty())
        std::copy(command_.damping().begin(), command_.damping().end(), damping_.begin());
      last_command_tick_ = k;
      // State -> torque latency of this command: from the publication of the RobotState it answers
      // (bridge stamp carried through every stage) to its arrival here. Diagnostics only.
      command_latency_ns_ = monotonicNs() - command_.header().bridge_stamp_ns();
      fresh_command_ = true;
      ever_commanded_ = true;
      ready = true;
    }
    return ready;
  }

  void handleEvents() {
    for (dds::EndpointBase* e : rt_.participant().endpoints()) {
      const std::uint32_t ev = e->takeEvents();
      if (e == command_reader_.get() && (ev & dds::kEventDeadlineMissed) && ever_commanded_) {
        if (!(safety_.reasons() & bridge::kSafeDeadlineMissed)) {
          std::cerr << "sim_bridge: JointCommand deadline missed -> safe mode\n";
        }
        safety_.trip(bridge::kSafeDeadlineMissed);
      }
    }
  }

  void onRequest(const msg::OperatorRequest& r) {
    if (r.command() == msg::OP_SAFE_MODE) {
      safety_.trip(bridge::kSafeOperator);
      std::cerr << "sim_bridge: operator requested safe mode\n";
    } else if (r.command() == msg::OP_PUSH) {
      const Vec3 f{r.force().x(), r.force().y(), r.force().z()};
      const bool ok = plant_->startPush(r.body().to_string(), f, r.duration());
      std::cerr << "sim_bridge: push on '" << r.body().to_string() << "' [" << f.x << ", " << f.y << ", "
                << f.z << "] N for " << r.duration() << " s "
                << (ok ? "started" : "REJECTED (unknown body or bad values)") << "\n";
    } else if (r.command() == msg::OP_REARM) {
      const bool was = safety_.rearm();
      std::cerr << "sim_bridge: re-armed by operator" << (was ? "" : " (was not in safe mode)") << "\n";
    }
  }

  // Starts every scheduled push whose time has come (simulation clock, so lockstep runs are
  // reproducible). Real-time safe: bounded by the number of pushes, no allocation.
  void startScheduledPushes() noexcept {
    for (auto& p : settings_.pushes) {
      if (p.done || plant_->time() + 1e-9 < p.start_s) continue;
      p.done = true;
      const bool ok = plant_->startPush(p.body, p.force, p.duration_s);
      std::fprintf(stderr, "sim_bridge: scheduled push on '%s' [%g, %g, %g] N for %g s at t = %.3f s %s\n",
                   p.body.c_str(), p.force.x, p.force.y, p.force.z, p.duration_s, plant_->time(),
                   ok ? "started" : "REJECTED");
    }
  }

  void applyAndStep() {
    startScheduledPushes();
    plant_->read(readout_);
    if (safety_.safe() || use_damping_mode_ || !ever_commanded_) {
      bridge::safeDampingTorque(readout_.joint_velocity, damping_, plant_->effortLimits(), applied_);
    } else {
      bridge::clampTorque(torque_, plant_->effortLimits(), applied_);
    }
    if (recorder_) recordRow();
    plant_->step(applied_);
  }

  // Recording: one row per tick with the state the tick started from and the torque applied during it.
  // Columns are documented in README.md ("Run folder").
  void openRecording(const std::string& dir) {
    std::filesystem::create_directories(dir);
    std::vector<std::string> cols{"tick", "time", "safe_reason"};
    const std::size_t n = plant_->numJoints();
    for (const char* group : {"q", "qd", "tau_measured", "tau_applied"}) {
      for (std::size_t i = 0; i < n; ++i)
        cols.push_back(std::string(group) + "_" + std::string(kJointNames[i]));
    }
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const std::string name(kContactNames[c]);
      for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) cols.push_back(name + "_" + a);
      cols.push_back(name + "_contact");
    }
    // Ground truth, contact forces in world axes (environment on robot), comparable with the wbc's.
    if (plant_->hasGroundTruth()) sim::appendGroundTruthColumns(cols);
    row_.assign(cols.size(), 0.0);
    recorder_ = std::make_unique<recording::CsvRecorder>(dir + "/bridge.csv", cols);
    // Wall-clock figures live in their own file so that bridge.csv stays bit-reproducible in lockstep.
    timing_recorder_ = std::make_unique<recording::CsvRecorder>(
        dir + "/bridge_timing.csv",
        std::vector<std::string>{"tick", "wall_s", "command_tick", "fresh_command", "latency_us",
                                 "wake_late_us", "step_us"},
        1u << 20);
  }

  // One row per tick of bridge_timing.csv: the tick applied, monotonic seconds since start, the tick of the
  // command applied during it, whether that command arrived since the previous tick (0 = a missed tick in
  // realtime), its state -> torque latency [us] (-1 when not fresh), how late the realtime loop woke [us],
  // the step time [us]. Real-time safe (CsvRecorder::record).
  void recordTiming(std::int64_t wake_late_ns, std::int64_t step_ns) noexcept {
    if (!timing_recorder_) return;
    const std::array<double, 7> row{static_cast<double>(tick_ - 1),
                                    static_cast<double>(monotonicNs() - start_ns_) * 1e-9,
                                    static_cast<double>(last_command_tick_),
                                    fresh_command_ ? 1.0 : 0.0,
                                    fresh_command_ ? static_cast<double>(command_latency_ns_) * 1e-3 : -1.0,
                                    static_cast<double>(wake_late_ns) * 1e-3,
                                    static_cast<double>(step_ns) * 1e-3};
    timing_recorder_->record(row);
    fresh_command_ = false;
  }

  void recordRow() noexcept {
    std::size_t i = 0;
    row_[i++] = static_cast<double>(tick_);
    row_[i++] = plant_->time();
    row_[i++] = static_cast<double>(safety_.reasons());
    for (const auto* v :
         {&readout_.joint_position, &readout_.joint_velocity, &readout_.joint_torque, &applied_}) {
      for (double x : *v) row_[i++] = x;
    }
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const auto& w = readout_.contact_wrench[c];
      for (double x : {w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z}) row_[i++] = x;
      row_[i++] = readout_.in_contact[c] ? 1.0 : 0.0;
    }
    if (plant_->hasGroundTruth()) {
      plant_->readGroundTruth(truth_);
      sim::writeGroundTruthRow(truth_, row_.data() + i);
    }
    recorder_->record(row_);
  }

  void publishTruth() {
    plant_->readGroundTruth(truth_);
    auto& g = truth_msg_;
    g.header() = state_.header();
    sim::fillGroundTruth(truth_, g);
    truth_writer_->write(g);
  }

  void publishState() {
    plant_->read(readout_);
    auto& h = state_.header();
    h.tick(tick_);
    h.time(plant_->time());
    const std::int64_t now = monotonicNs();
    h.bridge_stamp_ns(now);
    h.source_stamp_ns(now);
    state_.joint_position().assign(readout_.joint_position.begin(), readout_.joint_position.end());
    state_.joint_velocity().assign(readout_.joint_velocity.begin(), readout_.joint_velocity.end());
    state_.joint_torque().assign(readout_.joint_torque.begin(), readout_.joint_torque.end());
    auto& imu = state_.imu();
    imu.orientation().x(readout_.imu_orientation.x);
    imu.orientation().y(readout_.imu_orientation.y);
    imu.orientation().z(readout_.imu_orientation.z);
    imu.orientation().w(readout_.imu_orientation.w);
    imu.angular_velocity().x(readout_.imu_angular_velocity.x);
    imu.angular_velocity().y(readout_.imu_angular_velocity.y);
    imu.angular_velocity().z(readout_.imu_angular_velocity.z);
    imu.linear_acceleration().x(readout_.imu_linear_acceleration.x);
    imu.linear_acceleration().y(readout_.imu_linear_acceleration.y);
    imu.linear_acceleration().z(readout_.imu_linear_acceleration.z);
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      auto& s = state_.contacts()[c];
      const auto& w = readout_.contact_wrench[c];
      s.measured_wrench().force().x(w.force.x);
      s.measured_wrench().force().y(w.force.y);
      s.measured_wrench().force().z(w.force.z);
      s.measured_wrench().torque().x(w.torque.x);
      s.measured_wrench().torque().y(w.torque.y);
      s.measured_wrench().torque().z(w.torque.z);
      s.in_contact(readout_.in_contact[c]);
    }
    state_.bridge_state(safety_.safe() ? msg::BRIDGE_SAFE : msg::BRIDGE_RUNNING);
    state_.safe_reason(safety_.reasons());
    if (truth_writer_) publishTruth();  // before the state, so a stage joining both never waits on truth
    state_writer_->write(state_);
  }

  std::string status() const {
    return std::string(safety_.safe() ? "SAFE" : "running") +
           " reasons=" + std::to_string(safety_.reasons()) +
           " malformed=" + std::to_string(malformed_commands_) + " late=" + std::to_string(late_commands_) +
           " watchdog=" + std::to_string(watchdog_trips_) + " rearms=" + std::to_string(safety_.rearmCount());
  }

  node::Runtime rt_;
  BridgeSettings settings_;
  std::unique_ptr<sim::Plant> plant_;
  std::unique_ptr<dds::Writer<msg::RobotState>> state_writer_;
  std::unique_ptr<dds::Reader<msg::JointCommand>> command_reader_;
  std::unique_ptr<dds::Writer<msg::GroundTruth>> truth_writer_;
  msg::GroundTruth truth_msg_;
  sim::GroundTruthReadout truth_;
  std::unique_ptr<recording::CsvRecorder> recorder_, timing_recorder_;
  std::vector<double> row_;
  std::int64_t command_latency_ns_ = 0;
  bool fresh_command_ = false;
  msg::RobotState state_;
  msg::JointCommand command_;
  sim::SensorReadout readout_;
  std::vector<double> torque_, damping_, applied_;
  bridge::CommandLimits limits_;
  bridge::SafetySupervisor safety_;
  std::uint64_t tick_ = 0, last_command_tick_ = 0;
  bool ever_commanded_ = false, use_damping_mode_ = false;
  std::uint64_t malformed_commands_ = 0, late_commands_ = 0, watchdog_trips_ = 0;
  std::int64_t start_ns_ = monotonicNs();
};

std::unique_ptr<sim::Plant> makePlant(const NodeOptions& o) {
  bool placeholder = false;
  for (const auto& kv : o.extra) placeholder |= kv == "plant=placeholder";
  std::vector<std::string> given;
  const sim::WorldOverrides overrides = worldOverridesFrom(o, given);
  if (placeholder) {
    if (!given.empty())
      throw std::invalid_argument("--set " + given.front() +
                                  ": only with the Bullet plant (plant=placeholder has no simulated world)");
    return std::make_unique<sim::PlaceholderJointPlant>(sim::PlaceholderJointPlant::Config{});
  }
  try {
    const auto scenario = sim::loadScenario(sim::resolveScenarioPath(o.scenario));
    const auto physics =
        sim::loadPhysicsConfig(o.config.empty() ? sim::defaultPhysicsConfigPath() : o.config);
    if (overrides.ground_friction && !scenario.scene.ground.enabled) {
      throw std::invalid_argument("--set friction=" + formatNumber(*overrides.ground_friction) +
                                  ": the scenario '" + scenario.name + "' (" + scenario.source +
                                  ") has no ground");
    }
    return sim::makeBulletWorldPlant(scenario, physics, overrides);
  } catch (const sim::WorldConfigError& e) {
    throw std::invalid_argument(e.what());  // bad scenario/physics input: exit code 2
  }
}

}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("sim_bridge", argc, argv, true, [](const toro::NodeOptions& o) {
    SimBridge bridge(o, makePlant(o));
    return bridge.run();
  });
}
