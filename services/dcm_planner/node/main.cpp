// dcm_planner node: EstimatedState(k) -> PlannerCommand(k), OP_START_STANDUP -> the phase machine. What
// is planned is in toro/dcm_planner/planner.hpp; this file only wires (conversions in convert.hpp).
// Configuration: --config FILE, else services/dcm_planner/config/<scenario>.yaml, <scenario> being the
// --scenario name (or the file stem of a scenario file). Settings: --set standup_start=T overrides
// standup.start_time [s] (-1: only on OP_START_STANDUP; "config": the file's value).
// Recording (with --run-dir): <run_dir>/recording/planner.csv (toro/dcm_planner/record.hpp).
#include <iostream>
#include <string>
#include <vector>

#include "convert.hpp"
#include "toro/dcm_planner/planner.hpp"
#include "toro/dcm_planner/record.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace {
using namespace toro;

planning::PlannerConfig configFrom(const NodeOptions& o) {
  planning::PlannerConfig config =
      core::loadConfig<planning::PlannerConfig>(serviceConfigPath(o, TORO_PLANNER_CONFIG_DIR));
  Settings("dcm_planner")
      .text("standup_start",
            [&](const std::string& v) {  // a time, -1 (only on request) or "config" (the file's value)
              if (v != "config") config.standup.start_time = settingNumber("standup_start", v, -1.0, 3600.0);
            })
      .apply(o.extra);
  return config;
}

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer =
      rt.participant().makeWriter<msg::PlannerCommand>(dds::topics::kPlannerCommand, rt.periodicProfile());
  const planning::PlannerConfig config = configFrom(o);
  planning::PhasePlanner planner(config);
  planning::PlannerInput in;
  planning::PlannerOutput plan;
  msg::PlannerCommand out;
  node::reserveJointSequences(out);
  auto recorder = recording::openRunRecording(o.run_dir, "planner.csv", planning::recordColumns());
  std::vector<double> row(planning::recordColumns().size(), 0.0);
  std::cerr << "dcm_planner: scenario " << config.scenario << " (config " << config.source << "), "
            << (config.standup.enabled ? "stand-up configured" : "hold only") << "\n";
  planning::Phase last_phase = planning::Phase::kIdle;
  std::uint64_t malformed_requests = 0;

  node::Stage stage(rt, estimate);
  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t) {
    planning::toInput(estimate.latest(), in);
    planner.step(in, plan);
    planning::toMsg(plan, planner, out);
    node::carryHeader(estimate.latest().header(), out.header());
  };
  hooks.publish = [&] { writer->write(out); };
  hooks.after = [&](std::uint64_t k) {
    if (recorder) {
      planning::fillRecord(k, in, plan, planner, row);
      recorder->record(row);
    }
    if (plan.phase != last_phase) {  // a phase change is rare and worth a line
      std::cerr << "dcm_planner: tick " << k << " t " << in.time << " s: phase "
                << planning::toString(last_phase) << " -> " << planning::toString(plan.phase) << "\n";
      last_phase = plan.phase;
    }
  };
  hooks.on_request = [&](const msg::OperatorRequest& r) {
    switch (planning::classify(r)) {
      case planning::RequestKind::kOther:
        return;
      case planning::RequestKind::kUnknownCommand:
        ++malformed_requests;
        std::cerr << "dcm_planner: operator request " << r.sequence_number() << " has an unknown command "
                  << static_cast<int>(r.command()) << ": refused\n";
        return;
      case planning::RequestKind::kMalformedStart:
        ++malformed_requests;
        std::cerr << "dcm_planner: start request " << r.sequence_number()
                  << " is malformed (a start carries no body, force or duration): refused\n";
        return;
      case planning::RequestKind::kStartStandUp: {
        const planning::StartVerdict v = planner.requestStart();
        std::cerr << "dcm_planner: start request " << r.sequence_number() << " in phase "
                  << planning::toString(planner.phase()) << ": " << planning::toString(v) << "\n";
      }
    }
  };
  hooks.report = [&] {
    return node::StageReport{0, std::string("phase ") + planning::toString(last_phase) + ", refused starts " +
                                    std::to_string(planner.refusedStarts()) + ", malformed requests " +
                                    std::to_string(malformed_requests) + ", rejected estimates " +
                                    std::to_string(planner.rejectedInputs())};
  };
  stage.run(hooks);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("dcm_planner", argc, argv, false, run);
}
