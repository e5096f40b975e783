// dcm_planner node: EstimatedState(k) -> PlannerCommand(k), OP_START_STANDUP -> the phase machine. What
// is planned is in toro/dcm_planner/planner.hpp; this file only converts and wires.
// Configuration: --config FILE, else services/dcm_planner/config/<scenario>.yaml, <scenario> being the
// --scenario name (or the file stem of a scenario file). Settings: --set standup_start=T overrides
// standup.start_time [s] (-1: only on OP_START_STANDUP; "config": the file's value).
// Recording (with --run-dir): <run_dir>/recording/planner.csv, one row per computed tick (sim-time values
// only: lockstep recordings stay reproducible), columns in plannerColumns().
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>

#include "toro/dcm_planner/planner.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace {
using namespace toro;

msg::StandUpPhase toMsg(planning::Phase p) noexcept {
  switch (p) {
    case planning::Phase::Idle:
      return msg::PHASE_IDLE;
    case planning::Phase::Hold:
      return msg::PHASE_HOLD;
    case planning::Phase::Push:
      return msg::PHASE_PUSH;
    case planning::Phase::Rise:
      return msg::PHASE_RISE;
    case planning::Phase::Standing:
      return msg::PHASE_STANDING;
    case planning::Phase::Abort:
      return msg::PHASE_ABORT;
  }
  return msg::PHASE_ABORT;
}

// The IDL has no push-timeout cause: a push that ended by push.max_duration never met its condition
// (SWITCH_NOT_REACHED on the topic; planner.csv and the report keep the timeout apart).
msg::SwitchCause toMsg(planning::SwitchCause c) noexcept {
  switch (c) {
    case planning::SwitchCause::kDcmCondition:
      return msg::SWITCH_DCM_CONDITION;
    case planning::SwitchCause::kFixedTime:
      return msg::SWITCH_FIXED_TIME;
    case planning::SwitchCause::kNotReached:
    case planning::SwitchCause::kPushTimeout:
      return msg::SWITCH_NOT_REACHED;
  }
  return msg::SWITCH_NOT_REACHED;
}

void toInput(const msg::EstimatedState& e, planning::PlannerInput& in) noexcept {
  in.time = e.header().time();
  in.estimate_valid = e.valid();
  in.com = node::toVec3(e.com_position());
  in.com_velocity = node::toVec3(e.com_velocity());
  in.com_acceleration = node::toVec3(e.com_acceleration());
  in.dcm = node::toVec3(e.dcm());
  in.vrp = node::toVec3(e.vrp());
  in.dcm_time_constant = e.dcm_time_constant();
  in.base_orientation = node::toQuat(e.base_orientation());
  in.num_joints = e.joint_position().size();
  std::fill(in.q.begin(), in.q.end(), 0.0);
  std::copy_n(e.joint_position().begin(), std::min(in.num_joints, kNumJoints), in.q.begin());
}

void toMsg(const planning::PlannerOutput& p, const planning::PhasePlanner& planner,
           msg::PlannerCommand& out) {
  out.phase(toMsg(p.phase));
  for (std::size_t c = 0; c < kNumContacts; ++c) out.active_contacts()[c] = p.active_contacts[c];
  node::set(out.com_position_ref(), p.com_position_ref);
  node::set(out.com_velocity_ref(), p.com_velocity_ref);
  node::set(out.com_acceleration_ref(), p.com_acceleration_ref);
  for (std::size_t a = 0; a < 3; ++a) out.com_impedance_mask()[a] = p.com_impedance_mask[a];
  node::set(out.waist_orientation_ref(), p.waist_orientation_ref);
  node::set(out.waist_angular_velocity_ref(), p.waist_angular_velocity_ref);
  node::set(out.cam_ref(), p.cam_ref);
  node::set(out.cam_rate_ref(), p.cam_rate_ref);
  const auto n = static_cast<std::ptrdiff_t>(p.num_joints);
  out.joint_position_ref().assign(p.joint_position_ref.begin(), p.joint_position_ref.begin() + n);
  out.joint_velocity_ref().assign(p.joint_velocity_ref.begin(), p.joint_velocity_ref.begin() + n);
  auto& d = out.switch_diagnostics();
  node::set(d.dcm_cutoff(), p.dcm_cutoff);
  node::set(d.vrp_final(), p.vrp_final);
  d.alpha(p.alpha);
  d.horizon(p.horizon);
  d.condition(p.condition);
  d.arm_singularity(p.arm_singularity);
  d.elbow_angle_min(p.elbow_angle_min);
  d.command_time(planner.commandTime());
  d.switch_time(planner.switchTime());
  d.switch_cause(toMsg(planner.switchCause()));
  d.detach_time(planner.detachTime());
  d.detach_cause(static_cast<msg::DetachCause>(planner.detachCause()));
  d.standing_time(planner.standingTime());
  d.push_saturated(p.push_saturated);
  d.rise_height(planner.riseHeightTarget());
}

std::vector<std::string> plannerColumns() {
  std::vector<std::string> c{"tick", "time", "phase", "valid"};
  for (const char* v :
       {"com", "com_v", "com_a", "dcm", "vrp", "com_ref", "com_v_ref", "com_a_ref", "dcm_cutoff"}) {
    for (const char* a : {"x", "y", "z"}) c.push_back(std::string(v) + "_" + a);
  }
  for (const char* v : {"mask_x",
                        "condition",
                        "alpha",
                        "b",
                        "elbow_min",
                        "arm_singularity",
                        "push_saturated",
                        "cam_ref_y",
                        "cam_rate_ref_y",
                        "cam_region",
                        "r_hand_active",
                        "l_hand_active",
                        "waist_ref_qx",
                        "waist_ref_qy",
                        "waist_ref_qz",
                        "waist_ref_qw",
                        "command_time",
                        "switch_time",
                        "switch_cause",
                        "detach_time",
                        "detach_cause",
                        "standing_time",
                        "z_f"}) {
    c.emplace_back(v);
  }
  return c;
}

// One planner.csv row. Real-time safe (preallocated row).
void fillRow(std::uint64_t k, const planning::PlannerInput& in, const planning::PlannerOutput& p,
             const planning::PhasePlanner& planner, std::vector<double>& row) noexcept {
  std::size_t i = 0;
  row[i++] = static_cast<double>(k);
  row[i++] = in.time;
  row[i++] = static_cast<double>(toMsg(p.phase));
  row[i++] = in.estimate_valid ? 1.0 : 0.0;
  for (const Vec3* v : {&in.com, &in.com_velocity, &in.com_acceleration, &in.dcm, &in.vrp,
                        &p.com_position_ref, &p.com_velocity_ref, &p.com_acceleration_ref, &p.dcm_cutoff}) {
    row[i++] = v->x;
    row[i++] = v->y;
    row[i++] = v->z;
  }
  for (double v : {p.com_impedance_mask[0] ? 1.0 : 0.0,
                   p.condition,
                   p.alpha,
                   in.dcm_time_constant,
                   p.elbow_angle_min,
                   p.arm_singularity ? 1.0 : 0.0,
                   p.push_saturated ? 1.0 : 0.0,
                   p.cam_ref.y,
                   p.cam_rate_ref.y,
                   static_cast<double>(p.cam_region),
                   p.active_contacts[2] ? 1.0 : 0.0,
                   p.active_contacts[3] ? 1.0 : 0.0,
                   p.waist_orientation_ref.x,
                   p.waist_orientation_ref.y,
                   p.waist_orientation_ref.z,
                   p.waist_orientation_ref.w,
                   planner.commandTime(),
                   planner.switchTime(),
                   static_cast<double>(planner.switchCause()),
                   planner.detachTime(),
                   static_cast<double>(planner.detachCause()),
                   planner.standingTime(),
                   planner.riseHeightTarget()}) {
    row[i++] = v;
  }
}

// A start request carries nothing but the command: push fields set, or a command outside the enum, make
// it malformed (refused and counted, never acted on).
bool wellFormedStart(const msg::OperatorRequest& r) noexcept {
  const auto& f = r.force();
  return r.body().size() == 0 && f.x() == 0.0 && f.y() == 0.0 && f.z() == 0.0 && r.duration() == 0.0;
}

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer =
      rt.participant().makeWriter<msg::PlannerCommand>(dds::topics::kPlannerCommand, rt.periodicProfile());
  const std::string config_path = o.config.empty() ? std::string(TORO_PLANNER_CONFIG_DIR) + "/" +
                                                         planning::scenarioName(o.scenario) + ".yaml"
                                                   : o.config;
  planning::PlannerConfig config = planning::loadPlannerConfig(config_path);
  for (const auto& kv : o.extra) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "standup_start") {
      if (value != "config") config.standup.start_time = settingNumber(key, value, -1.0, 3600.0);
    } else {
      throw std::invalid_argument("dcm_planner: unknown setting --set " + kv + " (known: standup_start)");
    }
  }
  planning::PhasePlanner planner(config);
  planning::PlannerInput in;
  planning::PlannerOutput plan;
  msg::PlannerCommand out;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  std::unique_ptr<recording::CsvRecorder> recorder;
  std::vector<double> row;
  if (!o.run_dir.empty()) {
    std::filesystem::create_directories(o.run_dir + "/recording");
    const auto cols = plannerColumns();
    row.assign(cols.size(), 0.0);
    recorder = std::make_unique<recording::CsvRecorder>(o.run_dir + "/recording/planner.csv", cols, 1u << 20);
  }
  std::cerr << "dcm_planner: scenario " << config.scenario << " (config " << config.source << "), "
            << (config.standup.enabled ? "stand-up configured" : "hold only") << "\n";
  planning::Phase last_phase = planning::Phase::Idle;
  std::uint64_t malformed_requests = 0;

  auto on_wake = [&] {
    const bool fresh = estimate.drain();
    if (!estimate.has()) return;
    const std::uint64_t k = estimate.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (fresh) writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    const auto t0 = monotonicNs();
    toInput(estimate.latest(), in);
    planner.step(in, plan);
    toMsg(plan, planner, out);
    node::carryHeader(estimate.latest().header(), out.header());
    writer->write(out);
    if (recorder) {
      fillRow(k, in, plan, planner, row);
      recorder->record(row);
    }
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
    if (plan.phase != last_phase) {  // after the publication: a phase change is rare and worth a line
      std::cerr << "dcm_planner: tick " << k << " t " << in.time << " s: phase "
                << planning::toString(last_phase) << " -> " << planning::toString(plan.phase) << "\n";
      last_phase = plan.phase;
    }
  };
  auto on_request = [&](const msg::OperatorRequest& r) {
    if (r.command() != msg::OP_START_STANDUP) {
      if (static_cast<int>(r.command()) > static_cast<int>(msg::OP_PUSH)) {
        ++malformed_requests;
        std::cerr << "dcm_planner: operator request " << r.sequence_number() << " has an unknown command "
                  << static_cast<int>(r.command()) << ": refused\n";
      }
      return;
    }
    if (!wellFormedStart(r)) {
      ++malformed_requests;
      std::cerr << "dcm_planner: start request " << r.sequence_number()
                << " is malformed (a start carries no body, force or duration): refused\n";
      return;
    }
    const planning::StartVerdict v = planner.requestStart();
    std::cerr << "dcm_planner: start request " << r.sequence_number() << " in phase "
              << planning::toString(planner.phase()) << ": " << planning::toString(v) << "\n";
  };
  node::runStageLoop(
      rt, progress, on_wake, on_request,
      [&] {
        return node::StageReport{0, std::string("phase ") + planning::toString(last_phase) +
                                        ", refused starts " + std::to_string(planner.refusedStarts()) +
                                        ", malformed requests " + std::to_string(malformed_requests) +
                                        ", rejected estimates " + std::to_string(planner.rejectedInputs())};
      },
      std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("dcm_planner", argc, argv, false, run);
}
