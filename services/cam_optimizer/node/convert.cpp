#include "convert.hpp"

#include "toro/node/eigen_convert.hpp"

namespace toro::cam {

static_assert(static_cast<int>(msg::PHASE_IDLE) == static_cast<int>(Phase::kIdle) &&
              static_cast<int>(msg::PHASE_PUSH) == static_cast<int>(Phase::kPush) &&
              static_cast<int>(msg::PHASE_ABORT) == static_cast<int>(Phase::kAbort));
static_assert(static_cast<int>(msg::MOTION_OPTIMAL) == static_cast<int>(MotionStatus::kOptimal) &&
              static_cast<int>(msg::MOTION_FAILED) == static_cast<int>(MotionStatus::kFailed));

using node::set;
using node::toEigen;

void toInput(const msg::PlannerCommand& p, const msg::EstimatedState* e, MotionInput& in) noexcept {
  in.time = p.header().time();
  in.phase = static_cast<Phase>(p.phase());  // same enumerator order (static_assert above)
  in.active_contacts = p.active_contacts();
  in.com_position_ref = toEigen(p.com_position_ref());
  in.com_velocity_ref = toEigen(p.com_velocity_ref());
  in.com_acceleration_ref = toEigen(p.com_acceleration_ref());
  in.com_impedance_mask = p.com_impedance_mask();
  in.waist_orientation_ref = toEigen(p.waist_orientation_ref());
  in.waist_angular_velocity_ref = toEigen(p.waist_angular_velocity_ref());
  in.cam_ref = toEigen(p.cam_ref());
  const bool sizes =
      p.joint_position_ref().size() == kNumJoints && p.joint_velocity_ref().size() == kNumJoints;
  in.num_joint_refs = sizes ? kNumJoints : 0;
  for (std::size_t j = 0; sizes && j < kNumJoints; ++j) {
    in.joint_position_ref[static_cast<Eigen::Index>(j)] = p.joint_position_ref()[j];
    in.joint_velocity_ref[static_cast<Eigen::Index>(j)] = p.joint_velocity_ref()[j];
  }
  in.estimate_valid = e != nullptr && e->valid();
  if (!in.estimate_valid) return;
  in.base_position = toEigen(e->base_position());
  in.base_orientation = toEigen(e->base_orientation());
  in.num_joint_estimates = e->joint_position().size();
  for (std::size_t j = 0; j < kNumJoints && j < in.num_joint_estimates; ++j) {
    in.joint_position[static_cast<Eigen::Index>(j)] = e->joint_position()[j];
  }
}

void toMsg(const MotionInput& in, const MotionOutput& r, msg::MotionCommand& out) noexcept {
  out.phase(static_cast<msg::StandUpPhase>(in.phase));
  out.active_contacts() = r.active_contacts;
  set(out.com_position_cmd(), r.com_position);
  set(out.com_velocity_cmd(), r.com_velocity);
  set(out.com_acceleration_cmd(), r.com_acceleration);
  out.com_impedance_mask() = r.com_impedance_mask;
  set(out.waist_orientation_cmd(), r.waist_orientation);
  set(out.waist_angular_velocity_cmd(), r.waist_angular_velocity);
  out.joint_position_cmd().assign(r.joint_position.data(), r.joint_position.data() + kNumJoints);
  out.joint_velocity_cmd().assign(r.joint_velocity.data(), r.joint_velocity.data() + kNumJoints);
  set(out.cam_ref(), r.cam_ref);
  set(out.cam_achieved(), r.cam_achieved);
  out.status(static_cast<msg::MotionStatus>(r.status));  // same enumerator order
}

}  // namespace toro::cam
