#include "convert.hpp"

#include <toro/core/enum_table.hpp>
#include <toro/core/robot_layout.hpp>

#include "toro/node/eigen_convert.hpp"

namespace toro::wbc {
namespace {

void setWrench(msg::Wrench& out, const model::Vector6d& w) noexcept {
  out.force().x(w[0]);
  out.force().y(w[1]);
  out.force().z(w[2]);
  out.torque().x(w[3]);
  out.torque().y(w[4]);
  out.torque().z(w[5]);
}

}  // namespace

InputCheck toInput(const msg::EstimatedState& e, const msg::MotionCommand& mc, WbcInput& in,
                   bool& held_posture) noexcept {
  held_posture = false;
  if (!e.valid()) return InputCheck::kNoValidEstimate;
  const auto n = static_cast<std::size_t>(in.joint_position_cmd.size());
  if (e.joint_position().size() != n || e.joint_velocity().size() != n) return InputCheck::kBadJointCount;
  node::toModelState(e, in.q, in.v);  // sizes checked above
  in.com_position_cmd = node::toEigen(mc.com_position_cmd());
  in.com_velocity_cmd = node::toEigen(mc.com_velocity_cmd());
  in.com_acceleration_cmd = node::toEigen(mc.com_acceleration_cmd());
  in.waist_orientation_cmd = node::toEigen(mc.waist_orientation_cmd());
  in.waist_angular_velocity_cmd = node::toEigen(mc.waist_angular_velocity_cmd());
  for (std::size_t a = 0; a < 3; ++a) in.com_impedance_mask[a] = mc.com_impedance_mask()[a];
  for (std::size_t c = 0; c < kContactCount; ++c) in.active_contacts[c] = mc.active_contacts()[c];
  if (mc.joint_position_cmd().size() == n && mc.joint_velocity_cmd().size() == n) {
    for (std::size_t j = 0; j < n; ++j) {
      in.joint_position_cmd[static_cast<Eigen::Index>(j)] = mc.joint_position_cmd()[j];
      in.joint_velocity_cmd[static_cast<Eigen::Index>(j)] = mc.joint_velocity_cmd()[j];
    }
  } else {
    // No joint command: hold the current posture of the free joints (stiffness inactive, damping on).
    held_posture = true;
    in.joint_position_cmd = in.q.tail(static_cast<Eigen::Index>(n));
    in.joint_velocity_cmd.setZero();
  }
  return InputCheck::kOk;
}

msg::QpStatus toMsg(qp::QpStatus s) noexcept {
  return core::enumEntry<qp::QpStatus::kInvalidInput>(
      s,
      {msg::QP_OPTIMAL, msg::QP_INFEASIBLE, msg::QP_ITERATION_LIMIT, msg::QP_NOT_POSITIVE_DEFINITE,
       msg::QP_INVALID_INPUT},
      msg::QP_INVALID_INPUT);
}

void toMsg(const TickDecision& d, const WbcOutput& r, const Eigen::VectorXd& damping,
           msg::JointCommand& command, msg::WbcStatus& status) noexcept {
  const auto n = static_cast<std::size_t>(damping.size());
  command.damping().assign(damping.data(), damping.data() + n);
  status.fallback_ticks(d.qp_run ? static_cast<std::uint32_t>(r.fallback_ticks) : 0u);
  if (d.torque) {
    command.torque().assign(r.tau.data(), r.tau.data() + n);
    command.mode(msg::COMMAND_TORQUE);
    status.qp_status(toMsg(r.qp_status));
    status.qp_iterations(static_cast<std::uint32_t>(r.qp_iterations));
    status.qp_solve_time_us(r.qp_solve_time_us);
    status.torque_saturated().resize(n);
    for (std::size_t j = 0; j < n; ++j) status.torque_saturated()[j] = r.torque_saturated[j] != 0;
    for (std::size_t c = 0; c < kContactCount; ++c) {
      setWrench(status.contact_wrenches()[c], r.contact_wrenches[c]);
      status.contact_active()[c] = r.contact_in_qp[c];
    }
    setWrench(status.com_wrench_desired(), r.com_wrench_desired);
    setWrench(status.com_wrench_achieved(), r.com_wrench_achieved);
    return;
  }
  command.torque().assign(n, 0.0);
  command.mode(msg::COMMAND_DAMPING);
  msg::QpStatus why = msg::QP_NOT_RUN;
  if (d.qp_run) {
    const bool invalid_input = d.record_status == static_cast<std::uint8_t>(WbcStepStatus::kInvalidInput);
    why = r.qp_run ? toMsg(r.qp_status) : (invalid_input ? msg::QP_INVALID_INPUT : msg::QP_NOT_RUN);
  }
  status.qp_status(why);
  status.qp_iterations(0);
  status.qp_solve_time_us(0.0);
  status.torque_saturated().assign(n, false);
  for (std::size_t c = 0; c < kContactCount; ++c) {
    setWrench(status.contact_wrenches()[c], model::Vector6d::Zero());
    status.contact_active()[c] = false;
  }
  // A failed step still says what it wanted.
  setWrench(status.com_wrench_desired(), d.qp_run ? r.com_wrench_desired : model::Vector6d::Zero());
  setWrench(status.com_wrench_achieved(), model::Vector6d::Zero());
}

std::vector<std::string> recordColumns() {
  std::vector<std::string> c{"tick",           "step_status", "qp_status", "qp_iterations",
                             "fallback_ticks", "com_cmd_x",   "com_cmd_y", "com_cmd_z"};
  for (const char* w : {"des", "ach"}) {
    for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"})
      c.push_back(std::string("com_wrench_") + w + "_" + a);
  }
  for (std::size_t k = 0; k < toro::kNumContacts; ++k) {
    const std::string name(toro::kContactNames[k]);
    for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) c.push_back("cmd_" + name + "_" + a);
    c.push_back("qp_" + name);
  }
  return c;
}

void fillRecord(std::uint64_t k, const TickDecision& d, const WbcInput& in, const msg::WbcStatus& status,
                std::span<double> row) noexcept {
  std::size_t i = 0;
  row[i++] = static_cast<double>(k);
  row[i++] = static_cast<double>(d.record_status);
  row[i++] = static_cast<double>(status.qp_status());
  row[i++] = static_cast<double>(status.qp_iterations());
  row[i++] = static_cast<double>(status.fallback_ticks());
  for (int a = 0; a < 3; ++a) row[i++] = in.com_position_cmd[a];
  for (const msg::Wrench* w : {&status.com_wrench_desired(), &status.com_wrench_achieved()}) {
    for (double x : {w->force().x(), w->force().y(), w->force().z(), w->torque().x(), w->torque().y(),
                     w->torque().z()}) {
      row[i++] = x;
    }
  }
  for (std::size_t c = 0; c < toro::kNumContacts; ++c) {
    const msg::Wrench& w = status.contact_wrenches()[c];
    for (double x :
         {w.force().x(), w.force().y(), w.force().z(), w.torque().x(), w.torque().y(), w.torque().z()}) {
      row[i++] = x;
    }
    row[i++] = status.contact_active()[c] ? 1.0 : 0.0;
  }
}

}  // namespace toro::wbc
