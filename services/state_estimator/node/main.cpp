// state_estimator node: RobotState(k) [+ WbcStatus(k-1)] [+ GroundTruth(k)] -> EstimatedState(k).
//
// Lockstep: the step of tick k waits (bounded, wbc_wait_ms) for the wbc's status of tick k-1, whose
// achieved CoM force feeds the CoM observer (23)-(24), so that runs stay deterministic. It waits only
// while a WbcStatus writer is matched, and stops waiting after three consecutive timeouts until a status
// arrives again, so a missing or silent wbc costs three bounded waits, not one per tick. Realtime: the
// newest status is used when it is the one of tick k-1.
//
// Ground truth (toro/ground_truth, simulator only, optional): each published estimate is compared with
// the truth of its tick (CoM position/velocity error max/rms in the health message and the final report)
// and recorded in <run_dir>/recording/estimator.csv (flushed every csv_flush_rows ticks and on exit).
//
// --set source=truth: TRUTH MODE, FOR DIAGNOSIS ONLY. The estimate is the simulator's ground truth
// (base pose/twist, CoM, CoM velocity; DCM/VRP/CAM from them). In lockstep the step of tick k waits
// (bounded, truth_wait_ms) for GroundTruth(k).
//
// Settings (--set key=value): source=estimate|truth, urdf=PATH, wbc_wait_ms, truth_wait_ms,
// csv_flush_rows. --config FILE: estimator YAML (default services/state_estimator/config/<scenario>.yaml
// when that file exists, else services/state_estimator/config/estimator.yaml).
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "toro/core/shutdown.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace {
using namespace toro;

struct NodeSettings {
  std::string config_path = TORO_ESTIMATOR_DEFAULT_CONFIG;
  std::string urdf_path = TORO_ESTIMATOR_DEFAULT_URDF;
  bool truth_mode = false;
  std::int64_t wbc_wait_ns = 50'000'000;
  std::int64_t truth_wait_ns = 50'000'000;
  std::size_t csv_flush_rows = 500;
};

NodeSettings settingsFrom(const NodeOptions& o) {
  NodeSettings s;
  if (!o.config.empty()) {
    s.config_path = o.config;
  } else if (!o.scenario.empty() && o.scenario.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") ==
                                        std::string::npos) {
    // A scenario may bring its own estimator settings (e.g. contact thresholds for a seated robot whose
    // feet carry little): <config dir>/<scenario>.yaml when it exists, else the default file.
    const std::filesystem::path dir = std::filesystem::path(TORO_ESTIMATOR_DEFAULT_CONFIG).parent_path();
    const std::filesystem::path own = dir / (o.scenario + ".yaml");
    if (std::filesystem::exists(own)) s.config_path = own.string();
  }
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    auto num = [&](double lo, double hi) { return settingNumber(key, value, lo, hi); };
    if (key == "source") {
      if (value != "estimate" && value != "truth") {
        throw std::invalid_argument("--set source=" + value + ": expected 'estimate' or 'truth'");
      }
      s.truth_mode = value == "truth";
    } else if (key == "urdf") {
      s.urdf_path = value;
    } else if (key == "wbc_wait_ms") {
      s.wbc_wait_ns = static_cast<std::int64_t>(num(0, 10000) * 1e6);
    } else if (key == "truth_wait_ms") {
      s.truth_wait_ns = static_cast<std::int64_t>(num(0, 10000) * 1e6);
    } else if (key == "csv_flush_rows") {
      s.csv_flush_rows = static_cast<std::size_t>(num(1, 100000));
    } else {
      throw std::invalid_argument(
          "--set " + key +
          ": unknown state_estimator setting (source, urdf, wbc_wait_ms, truth_wait_ms, "
          "csv_flush_rows)");
    }
  }
  return s;
}

void toFrame(const msg::RobotState& s, estimation::SensorFrame& f) noexcept {
  f.time = s.header().time();
  f.num_joints = s.joint_position().size();
  const std::size_t n = std::min<std::size_t>(f.num_joints, kNumJoints);
  for (std::size_t i = 0; i < n; ++i) {
    f.q[i] = s.joint_position()[i];
    f.qd[i] = i < s.joint_velocity().size() ? s.joint_velocity()[i] : std::nan("");
    f.tau[i] = i < s.joint_torque().size() ? s.joint_torque()[i] : 0.0;
  }
  f.imu_orientation = node::toQuat(s.imu().orientation());
  f.imu_angular_velocity = node::toVec3(s.imu().angular_velocity());
  f.imu_linear_acceleration = node::toVec3(s.imu().linear_acceleration());
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    f.contact_force[c] = node::toVec3(s.contacts()[c].measured_wrench().force());
    f.contact_torque[c] = node::toVec3(s.contacts()[c].measured_wrench().torque());
  }
}

void toTruth(const msg::GroundTruth& g, estimation::TruthFrame& t) noexcept {
  t.base_position = node::toVec3(g.base_position());
  t.base_orientation = node::toQuat(g.base_orientation());
  t.base_linear_velocity = node::toVec3(g.base_linear_velocity());
  t.base_angular_velocity = node::toVec3(g.base_angular_velocity());
  t.com = node::toVec3(g.com_position());
  t.com_velocity = node::toVec3(g.com_velocity());
  for (std::size_t c = 0; c < kNumContacts; ++c)
    t.contact_force_world[c] = node::toVec3(g.contact_wrenches()[c].force());
  t.external_force = node::toVec3(g.external_force());
}

void fromEstimate(const estimation::EstimateFrame& e, msg::EstimatedState& out) noexcept {
  const auto n = static_cast<std::ptrdiff_t>(std::min<std::size_t>(e.num_joints, kNumJoints));
  out.joint_position().assign(e.q.begin(), e.q.begin() + n);
  out.joint_velocity().assign(e.qd.begin(), e.qd.begin() + n);
  node::set(out.base_orientation(), e.base_orientation);
  node::set(out.base_angular_velocity(), e.base_angular_velocity);
  node::set(out.base_position(), e.base_position);
  node::set(out.base_linear_velocity(), e.base_linear_velocity);
  node::set(out.com_position(), e.com);
  node::set(out.com_velocity(), e.com_velocity);
  node::set(out.com_acceleration(), e.com_acceleration);
  node::set(out.dcm(), e.dcm);
  node::set(out.vrp(), e.vrp);
  out.dcm_time_constant(e.dcm_time_constant);
  node::set(out.centroidal_angular_momentum(), e.cam);
  for (std::size_t c = 0; c < kNumContacts; ++c) out.contact_states()[c] = e.contact[c];
  out.valid(e.valid);
}

// The truth of one tick, as far as the evaluation needs it.
struct TruthSample {
  std::uint64_t tick = 0;
  Vec3 com, com_velocity, base_position;
};

// Fixed-size FIFO (no allocation after construction).
template <class T, std::size_t N>
class Ring {
 public:
  bool empty() const noexcept { return size_ == 0; }
  std::size_t size() const noexcept { return size_; }
  T& front() noexcept { return items_[head_]; }
  const T& at(std::size_t i) const noexcept { return items_[(head_ + i) % N]; }
  void pop() noexcept {
    head_ = (head_ + 1) % N;
    --size_;
  }
  /// Pushes; when full, the oldest item is dropped (returned true).
  bool push(const T& t) noexcept {
    bool dropped = false;
    if (size_ == N) {
      pop();
      dropped = true;
    }
    items_[(head_ + size_) % N] = t;
    ++size_;
    return dropped;
  }

 private:
  std::array<T, N> items_{};
  std::size_t head_ = 0, size_ = 0;
};

constexpr std::uint64_t kTruthMatchTicks = 8;  // an estimate waits this many ticks for its truth

int run(const NodeOptions& o) {
  const NodeSettings settings = settingsFrom(o);
  const estimation::EstimatorConfig config = estimation::loadEstimatorConfig(settings.config_path);
  model::Model model;
  try {
    model = model::loadModelFromUrdfFile(settings.urdf_path);
  } catch (const model::ModelError& e) {
    throw std::invalid_argument(std::string("robot model: ") + e.what());
  }
  estimation::StateEstimator estimator(model, config);

  std::unique_ptr<estimation::EstimatorCsvRecorder> recorder;
  if (!o.run_dir.empty()) {
    const std::filesystem::path dir = std::filesystem::path(o.run_dir) / "recording";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
    recorder = std::make_unique<estimation::EstimatorCsvRecorder>((dir / "estimator.csv").string(),
                                                                  settings.csv_flush_rows);
  }

  node::Runtime rt(o);
  node::Input<msg::RobotState> robot(rt, dds::topics::kRobotState);
  node::Input<msg::WbcStatus> wbc(rt, dds::topics::kWbcStatus);
  auto truth_reader = rt.participant().makeReader<msg::GroundTruth>(dds::topics::kGroundTruth,
                                                                    rt.periodicProfile(), &rt.notifier());
  auto writer =
      rt.participant().makeWriter<msg::EstimatedState>(dds::topics::kEstimatedState, rt.periodicProfile());

  estimation::SensorFrame frame;
  estimation::TruthFrame truth_frame;
  estimation::EstimateFrame estimate;
  estimation::EstimationErrorStats errors;
  msg::EstimatedState out;
  msg::GroundTruth truth_msg, truth_latest;
  bool have_truth = false;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  Ring<TruthSample, 16> truths;
  Ring<estimation::EstimatorRecord, 16> pending;

  std::uint64_t steps_without_wbc = 0, steps_without_truth = 0, wbc_used = 0, faults = 0;
  int consecutive_wbc_timeouts = 0;
  bool wbc_silent = false;
  std::int64_t waiting_since = 0;
  bool waiting = false;
  const std::string mode_name =
      settings.truth_mode ? "SOURCE=TRUTH (ground truth, DIAGNOSIS ONLY)" : "source=estimate";
  std::cerr << "state_estimator: " << mode_name << "; config " << config.source << ", model "
            << settings.urdf_path
            << (recorder ? ", recording " + recorder->path() : std::string(", no recording (no run dir)"))
            << "\n";

  auto drainTruth = [&] {
    while (truth_reader->take(truth_msg)) {
      TruthSample t;
      t.tick = truth_msg.header().tick();
      t.com = node::toVec3(truth_msg.com_position());
      t.com_velocity = node::toVec3(truth_msg.com_velocity());
      t.base_position = node::toVec3(truth_msg.base_position());
      truths.push(t);
      if (!have_truth || t.tick >= truth_latest.header().tick()) {
        std::swap(truth_latest, truth_msg);
        have_truth = true;
      }
    }
  };
  // Pairs pending estimates with the truth of their tick and records them (oldest first). `all`: at exit.
  auto settle = [&](std::uint64_t newest_tick, bool all) {
    while (!pending.empty()) {
      estimation::EstimatorRecord& r = pending.front();
      for (std::size_t i = 0; i < truths.size() && !r.has_truth; ++i) {
        const TruthSample& t = truths.at(i);
        if (t.tick != r.tick) continue;
        r.has_truth = true;
        r.com_true = t.com;
        r.com_velocity_true = t.com_velocity;
        r.base_position_true = t.base_position;
      }
      if (!r.has_truth && !all && r.tick + kTruthMatchTicks > newest_tick) break;
      if (r.has_truth && r.valid) errors.add(r.com, r.com_velocity, r.com_true, r.com_velocity_true);
      if (recorder) recorder->append(r);
      pending.pop();
    }
    if (recorder && (all || recorder->flushDue())) recorder->flush();
  };

  auto on_wake = [&] {
    const bool fresh = robot.drain();
    if (wbc.drain() && wbc.has() && wbc.tick() + 1 >= robot.tick()) {
      consecutive_wbc_timeouts = 0;
      wbc_silent = false;
    }
    drainTruth();
    if (!robot.has()) return;
    const std::uint64_t k = robot.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (!fresh) return;
      writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    const bool lockstep = o.mode == RunMode::Lockstep;
    const bool wbc_current = wbc.has() && wbc.tick() + 1 >= k;
    const bool need_wbc = lockstep && k > 0 && !wbc_current && !wbc_silent && wbc.reader().matched() > 0;
    const bool truth_current = have_truth && truth_latest.header().tick() >= k;
    const bool need_truth = settings.truth_mode && lockstep && !truth_current;
    if (need_wbc || need_truth) {
      if (!waiting) {
        waiting = true;
        waiting_since = monotonicNs();
      }
      const std::int64_t waited = monotonicNs() - waiting_since;
      if (need_wbc && waited < settings.wbc_wait_ns) return;
      if (need_truth && waited < settings.truth_wait_ns) return;
      if (need_wbc) {
        ++steps_without_wbc;
        if (++consecutive_wbc_timeouts >= 3 && !wbc_silent) {
          wbc_silent = true;
          std::cerr
              << "state_estimator: no WbcStatus for 3 ticks in a row; not waiting for it until one arrives\n";
        }
      }
      if (need_truth) ++steps_without_truth;
    }
    waiting = false;
    const auto t0 = monotonicNs();
    toFrame(robot.latest(), frame);
    if (settings.truth_mode) {
      if (have_truth) {
        toTruth(truth_latest, truth_frame);
        estimator.stepFromTruth(frame, truth_frame, estimate);
        if (truth_latest.header().tick() != k) estimate.valid = false;  // a stale truth is no estimate
      } else {
        estimate = estimation::EstimateFrame{};
        estimate.time = frame.time;
      }
      if (!truth_current && !lockstep) ++steps_without_truth;
    } else {
      estimation::CoMForceFeedback feedback;
      if (wbc.has() && wbc.tick() + 1 == k) {
        // The achieved force is the applied solution's when the QP solved, or when the wbc fell back on its
        // last good solution; a damping fallback reports zero, which is no support and must not be read
        // as free fall.
        const msg::WbcStatus& st = wbc.latest();
        const bool solved = st.qp_status() == msg::QP_OPTIMAL || st.qp_status() == msg::QP_ITERATION_LIMIT;
        const Vec3 f = node::toVec3(st.com_wrench_achieved().force());
        if ((solved || st.fallback_ticks() > 0) && (f.x != 0.0 || f.y != 0.0 || f.z != 0.0)) {
          feedback.available = true;
          feedback.force = f;
          ++wbc_used;
        }
      }
      estimator.step(frame, feedback, estimate);
    }
    fromEstimate(estimate, out);
    node::carryHeader(robot.latest().header(), out.header());
    writer->write(out);
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);

    // Bookkeeping after the publication (not on the tick's critical path).
    if (estimate.fault != estimation::InputFault::kNone && faults++ == 0) {
      std::cerr << "state_estimator: tick " << k
                << ": RobotState rejected: " << estimation::toString(estimate.fault) << " (index "
                << estimate.fault_index << "); further rejections are counted\n";
    }
    estimation::EstimatorRecord r;
    r.tick = k;
    r.time = estimate.time;
    r.valid = estimate.valid;
    r.com = estimate.com;
    r.com_velocity = estimate.com_velocity;
    r.dcm = estimate.dcm;
    r.vrp = estimate.vrp;
    r.base_position = estimate.base_position;
    r.com_measured = estimate.com_measured;
    r.com_velocity_measured = estimate.com_velocity_measured;
    pending.push(r);
    settle(k, false);
  };

  std::string message;
  std::uint64_t message_at = ~0ull;
  auto describe = [&](bool full) {
    std::string s = settings.truth_mode ? "TRUTH MODE (diagnosis only); " : "";
    s += estimator.initialised() ? "" : "not initialised; ";
    if (full) {
      s += errors.summary() + "; WbcStatus used " + std::to_string(wbc_used) + ", waits timed out " +
           std::to_string(steps_without_wbc) + "; GroundTruth missing " +
           std::to_string(steps_without_truth) + "; rejected inputs " + std::to_string(faults) +
           (recorder ? "; recorded " + std::to_string(recorder->rowsWritten()) + " rows (dropped " +
                           std::to_string(recorder->rowsDropped()) + ", write errors " +
                           std::to_string(recorder->writeErrors()) + ") to " + recorder->path()
                     : "");
      return s;
    }
    char buf[128];
    if (errors.count() > 0) {
      std::snprintf(buf, sizeof buf, "CoM err max %.1f rms %.1f mm, vel max %.1f rms %.1f mm/s; ",
                    1e3 * errors.maxComError(), 1e3 * errors.rmsComError(),
                    1e3 * errors.maxComVelocityError(), 1e3 * errors.rmsComVelocityError());
      s += buf;
    }
    s += "wbc timeouts " + std::to_string(steps_without_wbc) + ", rejected " + std::to_string(faults);
    return s;
  };
  node::runStageLoop(
      rt, progress, on_wake, [](const msg::OperatorRequest&) {},
      [&] {
        if (shutdownRequested()) {  // the final report: settle what is pending and say everything
          settle(progress.last, true);
          return node::StageReport{0, describe(true)};
        }
        if (message_at == ~0ull || progress.processed >= message_at + 100 || !progress.any) {
          message = describe(false);
          message_at = progress.processed;
        }
        return node::StageReport{0, message};
      },
      std::chrono::milliseconds(5));
  settle(progress.last, true);
  std::cerr << "state_estimator: " << describe(true) << "\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("state_estimator", argc, argv, false, run);
}
