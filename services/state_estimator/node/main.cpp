// state_estimator node: RobotState(k) [+ WbcStatus(k-1)] [+ GroundTruth(k) in truth mode] ->
// EstimatedState(k). Lockstep: tick k waits (bounded, wbc_wait_ms) for the wbc's status of tick k-1 (runs
// stay deterministic; only while a WbcStatus writer is matched, and not after three timeouts in a row until
// one arrives: node::JoinRule). The CoM observer eq. (23)-(24) of tick k takes the achieved CoM force of the
// command that drove the step into RobotState(k): that of tick k-1-d with d the command delay (lockstep:
// --set lockstep_command_delay, the bridge's; realtime: 1), or the newest older one the bridge still held
// (wbc_feedback.hpp says which and when it counts).
// Every estimate is recorded in <run_dir>/recording/estimator.csv; its error against the simulator's
// ground truth is toro_report's (joined by tick with bridge.csv: diagnostics.hpp says why not here).
// --set source=truth: TRUTH MODE, FOR DIAGNOSIS ONLY: the estimate is the simulator's truth
// (toro/ground_truth, subscribed to in this mode only); lockstep waits (bounded, truth_wait_ms) for
// GroundTruth(k).
// Settings (--set): source=estimate|truth, urdf=PATH, wbc_wait_ms, truth_wait_ms, lockstep_command_delay.
// --config FILE, else services/state_estimator/config/<scenario>.yaml if it exists, else estimator.yaml.
#include <array>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <toro/model/robot_model.hpp>

#include "convert.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/diagnostics.hpp"

namespace {
using namespace toro;

struct NodeSettings {
  std::string urdf_path = TORO_ESTIMATOR_DEFAULT_URDF;
  bool truth_mode = false;
  std::chrono::nanoseconds wbc_wait = std::chrono::milliseconds(50);
  std::chrono::nanoseconds truth_wait = std::chrono::milliseconds(50);
  // The bridges' key (addLockstepCommandDelay), which the profile passes to both.
  std::uint64_t lockstep_command_delay = kDefaultLockstepCommandDelay;
};

NodeSettings settingsFrom(const NodeOptions& o) {
  NodeSettings s;
  auto ms = [](std::chrono::nanoseconds& out) {
    return [&out](double v) { out = std::chrono::nanoseconds(static_cast<std::int64_t>(v * 1e6)); };
  };
  Settings settings("state_estimator");
  settings.choice("source", {"estimate", "truth"}, [&](const std::string& v) { s.truth_mode = v == "truth"; })
      .text("urdf", [&](const std::string& v) { s.urdf_path = v; })
      .number("wbc_wait_ms", 0, 10000, "ms", ms(s.wbc_wait))
      .number("truth_wait_ms", 0, 10000, "ms", ms(s.truth_wait));
  addLockstepCommandDelay(settings, s.lockstep_command_delay);
  settings.apply(o.extra);
  return s;
}

int run(const NodeOptions& o) {
  const NodeSettings settings = settingsFrom(o);
  const std::filesystem::path config_dir = std::filesystem::path(TORO_ESTIMATOR_DEFAULT_CONFIG).parent_path();
  const estimation::EstimatorConfig config = core::loadConfig<estimation::EstimatorConfig>(
      serviceConfigPath(o, config_dir.string(), "estimator.yaml"));
  const model::Model model = model::loadRobotModel(settings.urdf_path);
  estimation::StateEstimator estimator(model, config);
  // Declared before everything that records into it: destroyed last, its destructor writes every row.
  const auto recorder = recording::openRunRecording(o.run_dir, "estimator.csv", estimation::recordColumns());
  std::cerr << "state_estimator: "
            << (settings.truth_mode ? "SOURCE=TRUTH (ground truth, DIAGNOSIS ONLY)" : "source=estimate")
            << "; config " << config.source << ", model " << settings.urdf_path
            << (recorder ? ", recording " + recorder->path() : std::string(", no recording (no run dir)"))
            << "\n";

  node::Runtime rt(o);
  node::Input<msg::RobotState> robot(rt, dds::topics::kRobotState);
  estimation::WbcReportHistory wbc_reports;
  node::Input<msg::WbcStatus> wbc(rt, dds::topics::kWbcStatus, [&](const msg::WbcStatus& s) {
    wbc_reports.add(s.header().tick(), estimation::toWbcReport(s));
  });
  const std::uint64_t command_delay = commandDelayTicks(o.mode, settings.lockstep_command_delay);
  std::optional<node::Input<msg::GroundTruth>> truth;
  if (settings.truth_mode) truth.emplace(rt, dds::topics::kGroundTruth);
  auto writer =
      rt.participant().makeWriter<msg::EstimatedState>(dds::topics::kEstimatedState, rt.periodicProfile());
  node::Stage stage(rt, robot);
  const std::size_t wbc_join = stage.join(wbc, {.tick = node::JoinRule::Tick::kPrevious,
                                                .lockstep_wait = settings.wbc_wait,
                                                .only_while_matched = true,
                                                .give_up_after = 3});
  const std::size_t truth_join =
      truth ? stage.join(*truth, {.lockstep_wait = settings.truth_wait}) : node::Stage::kMaxJoins;

  estimation::SensorFrame frame;
  estimation::TruthFrame truth_frame;
  estimation::EstimateFrame estimate;
  std::array<double, estimation::kRecordColumns> row{};
  msg::EstimatedState out;
  node::reserveJointSequences(out);
  std::uint64_t wbc_used = 0, faults = 0, truth_missing_realtime = 0;

  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t k) {
    estimation::toFrame(robot.latest(), frame);
    if (truth) {
      if (truth->has()) estimation::toTruth(truth->latest(), truth_frame);
      estimation::estimateFromTruth(estimator, frame, truth->has() ? &truth_frame : nullptr,
                                    truth->hasTick(k), estimate);
      if (o.mode == RunMode::kRealtime && !(truth->has() && truth->tick() >= k)) ++truth_missing_realtime;
    } else {
      estimation::CoMForceFeedback feedback;
      if (const estimation::WbcReport* applied = wbc_reports.appliedBefore(k, command_delay))
        feedback = estimation::feedbackFrom(*applied);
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
    if (recorder) {
      estimation::fillRecord(estimation::recordOf(k, estimate), row);
      recorder->record(row);
    }
  };
  auto describe = [&](bool full) {
    estimation::EstimatorHealth h;
    h.truth_mode = settings.truth_mode;
    h.initialised = estimator.initialised();
    h.wbc_used = wbc_used;
    h.wbc_timeouts = stage.timeouts(wbc_join);
    h.truth_missing = truth_missing_realtime + (settings.truth_mode ? stage.timeouts(truth_join) : 0);
    h.rejected = faults;
    return estimation::describe(h, recorder.get(), full);
  };
  std::string message;
  std::uint64_t message_at = ~0ull;
  hooks.report = [&] {
    if (shutdownRequested()) {  // the final report: say everything
      if (recorder) recorder->flush();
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
  if (recorder) recorder->flush();
  std::cerr << "state_estimator: " << describe(true) << "\n";
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("state_estimator", argc, argv, false, run);
}
