#include "print.hpp"

#include <iomanip>

#include "toro/core/enum_table.hpp"

namespace toro::topic_tool {
namespace {

std::ostream& operator<<(std::ostream& os, const msg::Vector3& v) {
  return os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
}
std::ostream& operator<<(std::ostream& os, const msg::Quaternion& q) {
  return os << "[" << q.x() << ", " << q.y() << ", " << q.z() << ", " << q.w() << "] (xyzw)";
}
std::ostream& operator<<(std::ostream& os, const msg::Wrench& w) {
  return os << "{force: " << w.force() << ", torque: " << w.torque() << "}";
}
template <class Seq>
void seq(std::ostream& os, const char* name, const Seq& s) {
  os << "  " << name << ": [";
  for (std::size_t i = 0; i < s.size(); ++i) os << (i ? ", " : "") << s[i];
  os << "]\n";
}
template <class Arr>
void flags(std::ostream& os, const char* name, const Arr& a) {
  os << "  " << name << ": [";
  for (std::size_t i = 0; i < a.size(); ++i) os << (i ? ", " : "") << (a[i] ? "true" : "false");
  os << "]\n";
}
void header(std::ostream& os, const char* type, const msg::TickHeader& h) {
  os << type << ":\n  tick: " << h.tick() << "\n  time: " << h.time()
     << "\n  bridge_stamp_ns: " << h.bridge_stamp_ns() << "\n  source_stamp_ns: " << h.source_stamp_ns()
     << "\n";
}
void prec(std::ostream& os) {
  os << std::setprecision(6);
}

}  // namespace

void print(std::ostream& os, const msg::RobotState& s) {
  prec(os);
  header(os, "RobotState", s.header());
  seq(os, "joint_position", s.joint_position());
  seq(os, "joint_velocity", s.joint_velocity());
  seq(os, "joint_torque", s.joint_torque());
  os << "  imu: {orientation: " << s.imu().orientation()
     << ", angular_velocity: " << s.imu().angular_velocity()
     << ", linear_acceleration: " << s.imu().linear_acceleration() << "}\n";
  for (std::size_t c = 0; c < s.contacts().size(); ++c) {
    os << "  contact[" << c << "]: {wrench: " << s.contacts()[c].measured_wrench()
       << ", in_contact: " << (s.contacts()[c].in_contact() ? "true" : "false") << "}\n";
  }
  os << "  bridge_state: "
     << (s.bridge_state() == msg::BRIDGE_SAFE      ? "SAFE"
         : s.bridge_state() == msg::BRIDGE_RUNNING ? "RUNNING"
                                                   : "STARTING")
     << "\n  safe_reason: " << s.safe_reason() << "\n";
}

void print(std::ostream& os, const msg::GroundTruth& s) {
  prec(os);
  header(os, "GroundTruth", s.header());
  os << "  base_position: " << s.base_position() << "\n  base_orientation: " << s.base_orientation()
     << "\n  base_linear_velocity: " << s.base_linear_velocity()
     << "\n  base_angular_velocity: " << s.base_angular_velocity() << "\n  com_position: " << s.com_position()
     << "\n  com_velocity: " << s.com_velocity() << "\n  external_force: " << s.external_force() << "\n";
  for (std::size_t c = 0; c < s.contact_wrenches().size(); ++c)
    os << "  contact_wrench[" << c << "]: " << s.contact_wrenches()[c] << "\n";
  flags(os, "contact_flags", s.contact_flags());
}

void print(std::ostream& os, const msg::EstimatedState& s) {
  prec(os);
  header(os, "EstimatedState", s.header());
  os << "  valid: " << (s.valid() ? "true" : "false") << "\n  base_position: " << s.base_position()
     << "\n  base_orientation: " << s.base_orientation()
     << "\n  base_linear_velocity: " << s.base_linear_velocity()
     << "\n  base_angular_velocity: " << s.base_angular_velocity() << "\n  com_position: " << s.com_position()
     << "\n  com_velocity: " << s.com_velocity() << "\n  com_acceleration: " << s.com_acceleration()
     << "\n  dcm: " << s.dcm() << "\n  vrp: " << s.vrp() << "\n  dcm_time_constant: " << s.dcm_time_constant()
     << "\n  centroidal_angular_momentum: " << s.centroidal_angular_momentum() << "\n";
  flags(os, "contact_states", s.contact_states());
  seq(os, "joint_position", s.joint_position());
  seq(os, "joint_velocity", s.joint_velocity());
}

const char* phaseName(msg::StandUpPhase p) {
  return core::enumEntry<msg::PHASE_ABORT>(p, {"IDLE", "HOLD", "PUSH", "RISE", "STANDING", "ABORT"}, "?");
}
const char* switchCauseName(msg::SwitchCause c) {
  return core::enumEntry<msg::SWITCH_FIXED_TIME>(c, {"not_reached", "dcm_condition", "fixed_time"}, "?");
}
const char* detachCauseName(msg::DetachCause c) {
  return core::enumEntry<msg::DETACH_SWITCH>(c, {"not_yet", "singularity", "switch"}, "?");
}

void print(std::ostream& os, const msg::PlannerCommand& s) {
  prec(os);
  header(os, "PlannerCommand", s.header());
  os << "  phase: " << phaseName(s.phase()) << "\n";
  flags(os, "active_contacts", s.active_contacts());
  os << "  com_position_ref: " << s.com_position_ref() << "\n  com_velocity_ref: " << s.com_velocity_ref()
     << "\n  com_acceleration_ref: " << s.com_acceleration_ref() << "\n";
  flags(os, "com_impedance_mask", s.com_impedance_mask());
  os << "  waist_orientation_ref: " << s.waist_orientation_ref() << "\n  cam_ref: " << s.cam_ref()
     << "\n  cam_rate_ref: " << s.cam_rate_ref() << "\n";
  const auto& d = s.switch_diagnostics();
  os << "  switch: {dcm_cutoff: " << d.dcm_cutoff() << ", vrp_final: " << d.vrp_final()
     << ", alpha: " << d.alpha() << ", horizon: " << d.horizon() << ", condition: " << d.condition()
     << ", arm_singularity: " << (d.arm_singularity() ? "true" : "false")
     << ", elbow_angle_min: " << d.elbow_angle_min() << ", command_time: " << d.command_time()
     << ", switch_time: " << d.switch_time() << ", switch_cause: " << switchCauseName(d.switch_cause())
     << ", detach_time: " << d.detach_time() << ", detach_cause: " << detachCauseName(d.detach_cause())
     << ", standing_time: " << d.standing_time()
     << ", push_saturated: " << (d.push_saturated() ? "true" : "false")
     << ", rise_height: " << d.rise_height() << "}\n";
  seq(os, "joint_position_ref", s.joint_position_ref());
}

void print(std::ostream& os, const msg::MotionCommand& s) {
  prec(os);
  header(os, "MotionCommand", s.header());
  os << "  phase: " << static_cast<int>(s.phase()) << "\n  status: " << static_cast<int>(s.status()) << "\n";
  flags(os, "active_contacts", s.active_contacts());
  os << "  com_position_cmd: " << s.com_position_cmd() << "\n  com_velocity_cmd: " << s.com_velocity_cmd()
     << "\n  com_acceleration_cmd: " << s.com_acceleration_cmd()
     << "\n  waist_orientation_cmd: " << s.waist_orientation_cmd() << "\n  cam_ref: " << s.cam_ref()
     << "\n  cam_achieved: " << s.cam_achieved() << "\n";
  seq(os, "joint_position_cmd", s.joint_position_cmd());
  seq(os, "joint_velocity_cmd", s.joint_velocity_cmd());
}

void print(std::ostream& os, const msg::JointCommand& s) {
  prec(os);
  header(os, "JointCommand", s.header());
  os << "  mode: " << (s.mode() == msg::COMMAND_DAMPING ? "DAMPING" : "TORQUE") << "\n";
  seq(os, "torque", s.torque());
  seq(os, "damping", s.damping());
}

void print(std::ostream& os, const msg::WbcStatus& s) {
  prec(os);
  header(os, "WbcStatus", s.header());
  os << "  qp_status: " << static_cast<int>(s.qp_status()) << "\n  qp_iterations: " << s.qp_iterations()
     << "\n  qp_solve_time_us: " << s.qp_solve_time_us() << "\n  fallback_ticks: " << s.fallback_ticks()
     << "\n  com_wrench_desired: " << s.com_wrench_desired()
     << "\n  com_wrench_achieved: " << s.com_wrench_achieved() << "\n";
  for (std::size_t c = 0; c < s.contact_wrenches().size(); ++c)
    os << "  contact_wrench[" << c << "]: " << s.contact_wrenches()[c] << "\n";
  flags(os, "contact_active", s.contact_active());
  flags(os, "torque_saturated", s.torque_saturated());
}

void print(std::ostream& os, const msg::OperatorRequest& s) {
  os << "OperatorRequest:\n  sequence_number: " << s.sequence_number()
     << "\n  command: " << static_cast<int>(s.command()) << "\n  target: '" << s.target().to_string()
     << "'\n  body: '" << s.body().to_string() << "'\n  force: " << s.force()
     << "\n  duration: " << s.duration() << "\n";
}

void print(std::ostream& os, const msg::ProcessHealth& s) {
  os << "ProcessHealth:\n  process: " << s.process().to_string() << "\n  pid: " << s.pid()
     << "\n  state: " << static_cast<int>(s.state()) << "\n  safe_reason: " << s.safe_reason()
     << "\n  last_tick: " << s.last_tick() << "\n  ticks_processed: " << s.ticks_processed()
     << "\n  step_time_us: {p50: " << s.step_time_us_p50() << ", p99: " << s.step_time_us_p99()
     << ", max: " << s.step_time_us_max() << "}\n  message: '" << s.message().to_string() << "'\n  topics:\n";
  for (const auto& t : s.topics()) {
    os << "    - {topic: " << t.topic().to_string() << ", role: " << (t.is_reader() ? "reader" : "writer")
       << ", samples: " << t.samples() << ", deadline_missed: " << t.deadline_missed()
       << ", watchdog_expired: " << t.watchdog_expired() << ", liveliness_lost: " << t.liveliness_lost()
       << ", matched: " << t.matched() << "}\n";
  }
}

}  // namespace toro::topic_tool
