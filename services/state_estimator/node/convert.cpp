#include "convert.hpp"

#include <algorithm>
#include <cmath>

#include "toro/node/convert.hpp"

namespace toro::estimation {

void toFrame(const msg::RobotState& s, SensorFrame& f) noexcept {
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

void toTruth(const msg::GroundTruth& g, TruthFrame& t) noexcept {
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

WbcReport toWbcReport(const msg::WbcStatus& st) noexcept {
  WbcReport r;
  r.qp_solved = st.qp_status() == msg::QP_OPTIMAL || st.qp_status() == msg::QP_ITERATION_LIMIT;
  r.fallback_ticks = st.fallback_ticks();
  r.com_force_achieved = node::toVec3(st.com_wrench_achieved().force());
  return r;
}

void toMsg(const EstimateFrame& e, msg::EstimatedState& out) noexcept {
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

}  // namespace toro::estimation
