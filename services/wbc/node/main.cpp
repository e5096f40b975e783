// wbc node: EstimatedState(k) + MotionCommand(k) -> WbcStatus(k), JointCommand(k). WbcStatus is written
// first: the estimator of tick k+1 waits for it, and the bridge starts tick k+1 on the JointCommand.
// The controller is toro::wbc::WholeBodyController (passivity-based WBC, paper §II-B, eq. (22)); what is
// commanded when it cannot run or fails is toro/wbc/tick.hpp's decision (joint damping, zero torques).
//
// Configuration: --config FILE if given, else services/wbc/config/<scenario>.yaml (<scenario>: the
// --scenario name, or the file stem of a scenario file).
// Recording (with --run-dir): <run_dir>/recording/wbc.csv, one row per computed tick (convert.hpp: step
// status, QP status, iterations, fallback ticks, the CoM command, desired and achieved CoM wrench and
// every contact's commanded wrench with its QP flag). Only simulation-time values, so lockstep
// recordings are reproducible (solve times are in the health report).
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <toro/model/robot_model.hpp>

#include "convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace {
using namespace toro;

int run(const NodeOptions& o) {
  // Start-up (may throw: bad URDF, bad config -> exit code 2 with the message).
  const model::Model model = model::loadRobotModel(TORO_URDF_PATH);
  const std::string config_path = serviceConfigPath(o, TORO_WBC_CONFIG_DIR);
  wbc::WbcConfig config;
  try {
    config = core::loadConfig<wbc::WbcConfig>(config_path);
  } catch (const wbc::WbcConfigError& e) {
    throw std::invalid_argument(e.what());  // bad input: exit code 2
  }
  wbc::WholeBodyController controller(model, std::move(config));
  auto recorder = recording::openRunRecording(o.run_dir, "wbc.csv", wbc::recordColumns());
  std::vector<double> row(wbc::recordColumns().size(), 0.0);
  std::cerr << "wbc: passivity-based whole-body controller, config " << config_path << "\n";

  node::Runtime rt(o);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  node::Input<msg::MotionCommand> motion(rt, dds::topics::kMotionCommand);
  auto command_writer =
      rt.participant().makeWriter<msg::JointCommand>(dds::topics::kJointCommand, rt.periodicProfile());
  auto status_writer =
      rt.participant().makeWriter<msg::WbcStatus>(dds::topics::kWbcStatus, rt.periodicProfile());
  wbc::WbcInput in(model);
  wbc::WbcOutput res(model);
  msg::JointCommand command;
  msg::WbcStatus status;
  node::reserveJointSequences(command);
  node::reserveJointSequences(status);
  wbc::InputCheck check = wbc::InputCheck::kOk;
  wbc::TickDecision decision;
  bool held_posture = false;
  std::array<bool, 4> logged{};  // one line each: invalid estimate, bad sizes, held posture, failure

  node::Stage stage(rt, motion);
  stage.join(estimate, {.required = true});
  stage.holdFirstPublishUntilMatched(*command_writer);  // the bridge's reader: across the robot link
  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t) {
    check = wbc::toInput(estimate.latest(), motion.latest(), in, held_posture);
    decision = wbc::runTick(controller, check, in, res);
    wbc::toMsg(decision, res, controller.safeDamping(), command, status);
    node::carryHeader(motion.latest().header(), status.header());
    node::carryHeader(motion.latest().header(), command.header());
  };
  hooks.publish = [&] {
    status_writer->write(status);
    command_writer->write(command);
  };
  hooks.after = [&](std::uint64_t k) {
    if (recorder) {
      wbc::fillRecord(k, decision, in, status, row);
      recorder->record(row);
    }
    auto once = [&](std::size_t i, bool when) { return when && !std::exchange(logged[i], true); };
    if (once(0, check == wbc::InputCheck::kNoValidEstimate)) {
      std::cerr << "wbc: EstimatedState.valid is false: commanding joint damping, QP not run\n";
    }
    if (once(1, check == wbc::InputCheck::kBadJointCount)) {
      std::cerr << "wbc: EstimatedState carries " << estimate.latest().joint_position().size() << "/"
                << estimate.latest().joint_velocity().size() << " joint positions/velocities, the robot has "
                << model.njoints << ": commanding joint damping\n";
    }
    if (once(2, held_posture)) {
      std::cerr << "wbc: MotionCommand has no " << model.njoints
                << "-joint position/velocity command: free joints hold their current position\n";
    }
    if (once(3, decision.qp_run && !decision.torque)) {
      std::cerr << "wbc: controller " << wbc::toString(res.status) << " (QP " << qp::toString(res.qp_status)
                << ") at tick " << k << ": commanding joint damping until restarted\n";
    }
  };
  hooks.report = [&] { return node::StageReport{0, decision.message}; };
  stage.run(hooks);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("wbc", argc, argv, false, run);
}
