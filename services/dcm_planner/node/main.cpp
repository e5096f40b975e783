// dcm_planner node: EstimatedState(k) -> PlannerCommand(k). See toro/dcm_planner/planner.hpp for what
// is planned (stand: IDLE until the estimate is valid, then STAND) and what is not yet.
// Configuration: --config FILE, else services/dcm_planner/config/<scenario>.yaml, <scenario> being the
// --scenario name (or the file stem of a scenario file).
#include <algorithm>
#include <iostream>

#include "toro/dcm_planner/planner.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"

namespace {
using namespace toro;

msg::StandUpPhase toMsg(planning::Phase p) noexcept {
  switch (p) {
    case planning::Phase::Idle:
      return msg::PHASE_IDLE;
    case planning::Phase::Stand:
      return msg::PHASE_STAND;
    case planning::Phase::Push:
      return msg::PHASE_PUSH;
    case planning::Phase::Rise:
      return msg::PHASE_RISE;
    case planning::Phase::Abort:
      return msg::PHASE_ABORT;
  }
  return msg::PHASE_ABORT;
}

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer =
      rt.participant().makeWriter<msg::PlannerCommand>(dds::topics::kPlannerCommand, rt.periodicProfile());
  const std::string config_path = o.config.empty() ? std::string(TORO_PLANNER_CONFIG_DIR) + "/" +
                                                         planning::scenarioName(o.scenario) + ".yaml"
                                                   : o.config;
  const planning::PlannerConfig config = planning::loadPlannerConfig(config_path);
  planning::PhasePlanner planner(config);
  planning::PlannerInput in;
  planning::PlannerOutput plan;
  msg::PlannerCommand out;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  std::cerr << "dcm_planner: scenario " << config.scenario << " (config " << config.source << "), stand mode "
            << (config.stand_mode == planning::StandMode::kTransition ? "transition" : "hold")
            << "; push/rise phases and the DCM switch condition not implemented yet\n";
  planning::Phase last_phase = planning::Phase::Idle;

  auto on_wake = [&] {
    const bool fresh = estimate.drain();
    if (!estimate.has()) return;
    const std::uint64_t k = estimate.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (!fresh) return;
      writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    const auto t0 = monotonicNs();
    const auto& e = estimate.latest();
    in.time = e.header().time();
    in.estimate_valid = e.valid();
    in.com = node::toVec3(e.com_position());
    in.com_velocity = node::toVec3(e.com_velocity());
    in.dcm = node::toVec3(e.dcm());
    in.vrp = node::toVec3(e.vrp());
    in.base_orientation = node::toQuat(e.base_orientation());
    in.num_joints = e.joint_position().size();
    std::fill(in.q.begin(), in.q.end(), 0.0);
    std::copy_n(e.joint_position().begin(), std::min(in.num_joints, kNumJoints), in.q.begin());
    planner.step(in, plan);
    out.phase(toMsg(plan.phase));
    for (std::size_t c = 0; c < kNumContacts; ++c) out.active_contacts()[c] = plan.active_contacts[c];
    node::set(out.com_position_ref(), plan.com_position_ref);
    node::set(out.com_velocity_ref(), plan.com_velocity_ref);
    node::set(out.com_acceleration_ref(), plan.com_acceleration_ref);
    for (std::size_t a = 0; a < 3; ++a) out.com_impedance_mask()[a] = plan.com_impedance_mask[a];
    node::set(out.waist_orientation_ref(), plan.waist_orientation_ref);
    node::set(out.waist_angular_velocity_ref(), plan.waist_angular_velocity_ref);
    node::set(out.cam_ref(), plan.cam_ref);
    node::set(out.cam_rate_ref(), plan.cam_rate_ref);
    out.joint_position_ref().assign(
        plan.joint_position_ref.begin(),
        plan.joint_position_ref.begin() + static_cast<std::ptrdiff_t>(plan.num_joints));
    out.switch_diagnostics().switch_time(-1.0);
    node::carryHeader(e.header(), out.header());
    writer->write(out);
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
    if (plan.phase != last_phase) {  // after the publication: a phase change is rare and worth a line
      std::cerr << "dcm_planner: tick " << k << " t " << in.time << " s: phase "
                << planning::toString(last_phase) << " -> " << planning::toString(plan.phase) << "\n";
      last_phase = plan.phase;
    }
  };
  node::runStageLoop(
      rt, progress, on_wake, [](const msg::OperatorRequest&) {},
      [&] {
        return node::StageReport{0, std::string("phase ") + planning::toString(last_phase) +
                                        ", rejected estimates " + std::to_string(planner.rejectedInputs())};
      },
      std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("dcm_planner", argc, argv, false, run);
}
