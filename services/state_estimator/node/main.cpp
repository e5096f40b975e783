// state_estimator node: RobotState(k) [+ WbcStatus(k-1)] [+ GroundTruth(k)] -> EstimatedState(k).
//
// Lockstep: the step of tick k waits (bounded, wbc_wait_ms) for the wbc's status of tick k-1, whose
// achieved CoM force feeds the CoM observer (23)-(24) (wbc_feedback.hpp says when), so that runs stay
// deterministic. It waits only while a WbcStatus writer is matched, and stops waiting after three
// consecutive timeouts until a status arrives again (node::JoinRule). Realtime: the newest status is used
// when it is the one of tick k-1.
//
// Ground truth (toro/ground_truth, simulator only, optional): each published estimate is compared with
// the truth of its tick (truth_comparison.hpp; CoM errors in the health message and the final report) and
// recorded in <run_dir>/recording/estimator.csv (flushed every csv_flush_rows ticks and on exit).
//
// --set source=truth: TRUTH MODE, FOR DIAGNOSIS ONLY. The estimate is the simulator's ground truth
// (base pose/twist, CoM, CoM velocity; DCM/VRP/CAM from them). In lockstep the step of tick k waits
// (bounded, truth_wait_ms) for GroundTruth(k).
//
// Settings (--set key=value): source=estimate|truth, urdf=PATH, wbc_wait_ms, truth_wait_ms,
// csv_flush_rows. --config FILE: estimator YAML (default services/state_estimator/config/<scenario>.yaml
// when that file exists, else services/state_estimator/config/estimator.yaml).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <toro/model/robot_model.hpp>

#include "convert.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/state_estimator/truth_comparison.hpp"

namespace {
using namespace toro;

struct NodeSettings {
  std::string urdf_path = TORO_ESTIMATOR_DEFAULT_URDF;
  bool truth_mode = false;
  std::chrono::nanoseconds wbc_wait = std::chrono::milliseconds(50);
  std::chrono::nanoseconds truth_wait = std::chrono::milliseconds(50);
  std::size_t csv_flush_rows = 500;
};

NodeSettings settingsFrom(const NodeOptions& o) {
  NodeSettings s;
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    auto ms = [&] {
      return std::chrono::nanoseconds(static_cast<std::int64_t>(settingNumber(key, value, 0, 10000) * 1e6));
    };
    if (key == "source") {
      if (value != "estimate" && value != "truth") {
        throw std::invalid_argument("--set source=" + value + ": expected 'estimate' or 'truth'");
      }
      s.truth_mode = value == "truth";
    } else if (key == "urdf") {
      s.urdf_path = value;
    } else if (key == "wbc_wait_ms") {
      s.wbc_wait = ms();
    } else if (key == "truth_wait_ms") {
      s.truth_wait = ms();
    } else if (key == "csv_flush_rows") {
      s.csv_flush_rows = static_cast<std::size_t>(settingNumber(key, value, 1, 100000));
    } else {
      throw std::invalid_argument(
          "--set " + key +
          ": unknown state_estimator setting (source, urdf, wbc_wait_ms, truth_wait_ms, "
          "csv_flush_rows)");
    }
  }
  return s;
}

int run(const NodeOptions& o) {
  const NodeSettings settings = settingsFrom(o);
  const std::filesystem::path config_dir = std::filesystem::path(TORO_ESTIMATOR_DEFAULT_CONFIG).parent_path();
  const estimation::EstimatorConfig config =
      estimation::loadEstimatorConfig(serviceConfigPath(o, config_dir.string(), "estimator.yaml"));
  const model::Model model = model::loadRobotModel(settings.urdf_path);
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
  estimation::TruthComparison comparison(recorder.get());
  std::cerr << "state_estimator: "
            << (settings.truth_mode ? "SOURCE=TRUTH (ground truth, DIAGNOSIS ONLY)" : "source=estimate")
            << "; config " << config.source << ", model " << settings.urdf_path
            << (recorder ? ", recording " + recorder->path() : std::string(", no recording (no run dir)"))
            << "\n";

  node::Runtime rt(o);
  node::Input<msg::RobotState> robot(rt, dds::topics::kRobotState);
  node::Input<msg::WbcStatus> wbc(rt, dds::topics::kWbcStatus);
  node::Input<msg::GroundTruth> truth(rt, dds::topics::kGroundTruth, [&](const msg::GroundTruth& g) {
    comparison.addTruth(g.header().tick(), node::toVec3(g.com_position()), node::toVec3(g.com_velocity()),
                        node::toVec3(g.base_position()));
  });
  auto writer =
      rt.participant().makeWriter<msg::EstimatedState>(dds::topics::kEstimatedState, rt.periodicProfile());
  node::Stage stage(rt, robot);
  const std::size_t wbc_join = stage.join(wbc, {.tick = node::JoinRule::Tick::kPrevious,
                                                .lockstep_wait = settings.wbc_wait,
                                                .only_while_matched = true,
                                                .give_up_after = 3});
  // The truth is waited for only in truth mode; otherwise it is only compared with.
  const std::size_t truth_join = settings.truth_mode
                                     ? stage.join(truth, {.lockstep_wait = settings.truth_wait})
                                     : (stage.drainAlso(truth), node::Stage::kMaxJoins);

  estimation::SensorFrame frame;
  estimation::TruthFrame truth_frame;
  estimation::EstimateFrame estimate;
  msg::EstimatedState out;
  node::reserveJointSequences(out);
  std::uint64_t wbc_used = 0, faults = 0, truth_missing_realtime = 0;

  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t k) {
    estimation::toFrame(robot.latest(), frame);
    if (settings.truth_mode) {
      if (truth.has()) {
        estimation::toTruth(truth.latest(), truth_frame);
        estimator.stepFromTruth(frame, truth_frame, estimate);
        if (truth.tick() != k) estimate.valid = false;  // a stale truth is no estimate
      } else {
        estimate = estimation::EstimateFrame{};
        estimate.time = frame.time;
      }
      if (o.mode == RunMode::Realtime && !(truth.has() && truth.tick() >= k)) ++truth_missing_realtime;
    } else {
      estimation::CoMForceFeedback feedback;
      if (wbc.hasTick(k - 1) && k > 0)
        feedback = estimation::feedbackFrom(estimation::toWbcReport(wbc.latest()));
      wbc_used += feedback.available ? 1 : 0;
      estimator.step(frame, feedback, estimate);
    }
    estimation::toMsg(estimate, out);
    node::carryHeader(robot.latest().header(), out.header());
  };
  hooks.publish = [&] { writer->write(out); };
  hooks.after = [&](std::uint64_t k) {
    if (estimate.fault != estimation::InputFault::kNone && faults++ == 0) {
      std::cerr << "state_estimator: tick " << k
                << ": RobotState rejected: " << estimation::toString(estimate.fault) << " (index "
                << estimate.fault_index << "); further rejections are counted\n";
    }
    comparison.addEstimate(estimation::recordOf(k, estimate));
    comparison.settle(k, false);
  };
  auto describe = [&](bool full) {
    const estimation::EstimationErrorStats& errors = comparison.errors();
    const std::uint64_t wbc_timeouts = stage.timeouts(wbc_join);
    std::string s = settings.truth_mode ? "TRUTH MODE (diagnosis only); " : "";
    s += estimator.initialised() ? "" : "not initialised; ";
    if (full) {
      const std::uint64_t truth_missing =
          truth_missing_realtime + (settings.truth_mode ? stage.timeouts(truth_join) : 0);
      s += errors.summary() + "; WbcStatus used " + std::to_string(wbc_used) + ", waits timed out " +
           std::to_string(wbc_timeouts) + "; GroundTruth missing " + std::to_string(truth_missing) +
           "; rejected inputs " + std::to_string(faults) +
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
    return s + "wbc timeouts " + std::to_string(wbc_timeouts) + ", rejected " + std::to_string(faults);
  };
  std::string message;
  std::uint64_t message_at = ~0ull;
  hooks.report = [&] {
    if (shutdownRequested()) {  // the final report: settle what is pending and say everything
      comparison.settle(stage.progress().last, true);
      return node::StageReport{0, describe(true)};
    }
    const node::TickProgress& p = stage.progress();
    if (message_at == ~0ull || p.processed >= message_at + 100 || !p.any) {
      message = describe(false);
      message_at = p.processed;
    }
    return node::StageReport{0, message};
  };
  stage.run(hooks);
  comparison.settle(stage.progress().last, true);
  std::cerr << "state_estimator: " << describe(true) << "\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("state_estimator", argc, argv, false, run);
}
