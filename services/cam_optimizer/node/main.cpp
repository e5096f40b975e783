// cam_optimizer node: PlannerCommand(k) + EstimatedState(k) -> MotionCommand(k), through
// toro::cam::MotionOptimizer (the whole-body motion optimizer of the CAM, paper §II-C eq. (8)-(10), eq. (19);
// see toro/cam_optimizer/optimizer.hpp for what each MotionCommand field holds and the statuses).
// Configuration: --config FILE, else services/cam_optimizer/config/<scenario>.yaml when it exists, else
// services/cam_optimizer/config/optimizer.yaml. Bad configuration: exit code 2 with the file, key and line.
// Recording (with --run-dir): <run_dir>/recording/cam.csv (toro/cam_optimizer/record.hpp). Health: totals
// of fallbacks and failures. This file only wires: conversions in convert.hpp, decisions in the library.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <toro/model/robot_model.hpp>

#include "convert.hpp"
#include "toro/cam_optimizer/optimizer.hpp"
#include "toro/cam_optimizer/record.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace {
using namespace toro;

int run(const NodeOptions& o) {
  // Start-up (may throw: bad URDF, bad configuration -> exit code 2 with the message).
  const model::Model model = model::loadRobotModel(TORO_URDF_PATH);
  const std::string config_path = serviceConfigPath(o, TORO_CAM_CONFIG_DIR, "optimizer.yaml");
  cam::MotionOptimizer optimizer(model, core::loadConfig<cam::OptimizerConfig>(config_path));
  const cam::MotionRecord record(model);
  auto recorder = recording::openRunRecording(o.run_dir, "cam.csv", cam::recordColumns());
  std::vector<double> row(cam::recordColumns().size(), 0.0);
  std::cerr << "cam_optimizer: CAM motion optimizer (8)-(10), (19), config " << config_path
            << (optimizer.config().enabled ? "" : " (DISABLED: pass-through)") << "\n";

  node::Runtime rt(o);
  node::Input<msg::PlannerCommand> plan(rt, dds::topics::kPlannerCommand);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer =
      rt.participant().makeWriter<msg::MotionCommand>(dds::topics::kMotionCommand, rt.periodicProfile());
  cam::MotionInput in;
  cam::MotionOutput res;
  msg::MotionCommand out;
  node::reserveJointSequences(out);
  cam::MotionNote last_note = cam::MotionNote::kNone;  // of the last fallback (health message)

  node::Stage stage(rt, plan);
  stage.join(estimate, {});  // lockstep: the estimate of the tick (published before the plan)
  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t) {
    cam::toInput(plan.latest(), estimate.has() ? &estimate.latest() : nullptr, in);
    optimizer.step(in, res);
    cam::toMsg(in, res, out);
    node::carryHeader(plan.latest().header(), out.header());
  };
  hooks.publish = [&] { writer->write(out); };
  hooks.after = [&](std::uint64_t k) {
    if (res.status == cam::MotionStatus::kFallback || res.status == cam::MotionStatus::kFailed)
      last_note = res.note;
    if (!recorder) return;
    record.fill(k, in, res, row);
    recorder->record(row);
  };
  hooks.report = [&] {
    node::StageReport r;
    if (res.fallback_total > 0 || res.failed_total > 0) {
      r.message = "fallbacks " + std::to_string(res.fallback_total) + " (failed " +
                  std::to_string(res.failed_total) + ", now " + std::to_string(res.fallback_consecutive) +
                  " consecutive, last: " + cam::toString(last_note) + ")";
    }
    return r;
  };
  stage.run(hooks);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("cam_optimizer", argc, argv, false, run);
}
