#include "convert.hpp"

#include <algorithm>

#include "toro/core/enum_table.hpp"
#include "toro/node/convert.hpp"

namespace toro::planning {

// planner.csv records the phase by its number (record.hpp): the library's order is the IDL's.
static_assert(static_cast<int>(Phase::kIdle) == msg::PHASE_IDLE &&
              static_cast<int>(Phase::kPush) == msg::PHASE_PUSH &&
              static_cast<int>(Phase::kStanding) == msg::PHASE_STANDING &&
              static_cast<int>(Phase::kAbort) == msg::PHASE_ABORT);
static_assert(static_cast<int>(DetachCause::kNotYet) == msg::DETACH_NOT_YET &&
              static_cast<int>(DetachCause::kSwitch) == msg::DETACH_SWITCH);

msg::StandUpPhase toMsg(Phase p) noexcept {
  return core::enumEntry<Phase::kAbort>(p,
                                        {msg::PHASE_IDLE, msg::PHASE_HOLD, msg::PHASE_PUSH, msg::PHASE_RISE,
                                         msg::PHASE_STANDING, msg::PHASE_ABORT},
                                        msg::PHASE_ABORT);
}

// The IDL has no push timeout: the push then ended without reaching the switch.
msg::SwitchCause toMsg(SwitchCause c) noexcept {
  return core::enumEntry<SwitchCause::kPushTimeout>(
      c,
      {msg::SWITCH_NOT_REACHED, msg::SWITCH_DCM_CONDITION, msg::SWITCH_FIXED_TIME, msg::SWITCH_NOT_REACHED},
      msg::SWITCH_NOT_REACHED);
}

void toInput(const msg::EstimatedState& e, PlannerInput& in) noexcept {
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

void toMsg(const PlannerOutput& p, const PhasePlanner& planner, msg::PlannerCommand& out) noexcept {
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
  d.detach_cause(static_cast<msg::DetachCause>(planner.detachCause()));  // same order (static_assert)
  d.standing_time(planner.standingTime());
  d.push_saturated(p.push_saturated);
  d.rise_height(planner.riseHeightTarget());
}

RequestKind classify(const msg::OperatorRequest& r) noexcept {
  if (static_cast<int>(r.command()) > static_cast<int>(msg::OP_PUSH)) return RequestKind::kUnknownCommand;
  if (r.command() != msg::OP_START_STANDUP) return RequestKind::kOther;
  // A start carries nothing but the command.
  const auto& f = r.force();
  const bool bare =
      r.body().size() == 0 && f.x() == 0.0 && f.y() == 0.0 && f.z() == 0.0 && r.duration() == 0.0;
  return bare ? RequestKind::kStartStandUp : RequestKind::kMalformedStart;
}

}  // namespace toro::planning
