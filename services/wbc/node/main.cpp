// wbc node: EstimatedState(k) + MotionCommand(k) -> WbcStatus(k), JointCommand(k). WbcStatus is written
// first: the estimator of tick k+1 waits for it, and the bridge starts tick k+1 on the JointCommand.
// The controller is toro::wbc::WholeBodyController (passivity-based WBC, paper §II-B, (22)).
//
// Configuration: --config FILE if given, else --scenario: a name selects services/wbc/config/<name>.yaml,
// a value containing '/' or ending in .yaml is read as a wbc configuration file.
// Safety: until EstimatedState.valid is true, and whenever the controller fails (QP failure beyond the
// fallback ticks, invalid input) or the sample sizes do not match the robot, the node commands
// COMMAND_DAMPING with zero torques and the configured damping gains.
// Recording (with --run-dir): <run_dir>/recording/wbc.csv, one row per computed tick: tick, step status
// (0 ok, 1 QP fallback, 2 failed, 3 invalid input, 4 no valid estimate), QP status (msg::QpStatus),
// iterations, fallback ticks, the CoM command, desired and achieved CoM wrench (6) and every contact's
// commanded wrench (environment on robot, world axes; hands: force, zero torque) with its QP flag. Only
// simulation-time values, so lockstep recordings are reproducible (solve times are in the health report).
#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>

#include <toro/core/robot_layout.hpp>
#include <toro/model/model.hpp>

#include "toro/node/eigen_convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/wbc/whole_body_controller.hpp"

namespace {
using namespace toro;

std::string configPath(const NodeOptions& o) {
  if (!o.config.empty()) return o.config;
  const std::string& s = o.scenario;
  const bool is_file =
      s.find('/') != std::string::npos || (s.size() > 5 && s.compare(s.size() - 5, 5, ".yaml") == 0);
  if (is_file) return s;
  if (s.empty() || s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
                       std::string::npos) {
    throw std::invalid_argument("wbc: --scenario '" + s + "' is neither a scenario name nor a .yaml file");
  }
  return std::string(TORO_WBC_CONFIG_DIR) + "/" + s + ".yaml";
}

msg::QpStatus toMsg(qp::QpStatus s) {
  switch (s) {
    case qp::QpStatus::Optimal:
      return msg::QP_OPTIMAL;
    case qp::QpStatus::Infeasible:
      return msg::QP_INFEASIBLE;
    case qp::QpStatus::IterationLimit:
      return msg::QP_ITERATION_LIMIT;
    case qp::QpStatus::NotPositiveDefinite:
      return msg::QP_NOT_POSITIVE_DEFINITE;
    case qp::QpStatus::InvalidInput:
      return msg::QP_INVALID_INPUT;
  }
  return msg::QP_INVALID_INPUT;
}

void setWrench(msg::Wrench& out, const model::Vector6d& w) {
  out.force().x(w[0]);
  out.force().y(w[1]);
  out.force().z(w[2]);
  out.torque().x(w[3]);
  out.torque().y(w[4]);
  out.torque().z(w[5]);
}

// Columns of wbc.csv (see the file comment).
std::vector<std::string> recordingColumns() {
  std::vector<std::string> c{"tick", "step_status", "qp_status", "qp_iterations", "fallback_ticks",
                             "com_cmd_x", "com_cmd_y", "com_cmd_z"};
  for (const char* w : {"des", "ach"}) {
    for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) c.push_back(std::string("com_wrench_") + w + "_" + a);
  }
  for (std::size_t k = 0; k < kNumContacts; ++k) {
    const std::string name(kContactNames[k]);
    for (const char* a : {"fx", "fy", "fz", "tx", "ty", "tz"}) c.push_back("cmd_" + name + "_" + a);
    c.push_back("qp_" + name);
  }
  return c;
}

int run(const NodeOptions& o) {
  // Start-up (may throw: bad URDF, bad config -> exit code 2 with the message).
  const model::Model model = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  if (model.njoints != static_cast<int>(kNumJoints)) {
    throw std::invalid_argument(std::string("wbc: ") + TORO_URDF_PATH + " has " +
                                std::to_string(model.njoints) + " joints, the message layout " +
                                std::to_string(kNumJoints));
  }
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (model.joint_names[j] != kJointNames[j]) {
      throw std::invalid_argument(std::string("wbc: joint ") + std::to_string(j) + " of " + TORO_URDF_PATH +
                                  " is '" + model.joint_names[j] + "', the message layout expects '" +
                                  std::string(kJointNames[j]) + "'");
    }
  }
  const std::string config_path = configPath(o);
  wbc::WbcConfig config;
  try {
    config = wbc::loadWbcConfigFile(config_path);
  } catch (const wbc::WbcConfigError& e) {
    throw std::invalid_argument(e.what());  // bad input: exit code 2
  }
  wbc::WholeBodyController controller(model, std::move(config));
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
  node::TickProgress progress;
  const auto n = static_cast<std::size_t>(model.njoints);
  const Eigen::VectorXd& safe_damping = controller.safeDamping();
  bool logged_invalid_estimate = false, logged_bad_sizes = false, logged_no_joint_cmd = false,
       logged_failure = false;
  std::unique_ptr<recording::CsvRecorder> recorder;
  std::vector<double> row;
  if (!o.run_dir.empty()) {
    std::filesystem::create_directories(o.run_dir + "/recording");
    const auto cols = recordingColumns();
    row.assign(cols.size(), 0.0);
    recorder = std::make_unique<recording::CsvRecorder>(o.run_dir + "/recording/wbc.csv", cols, 1u << 20);
  }
  // One wbc.csv row from the status just filled. Real-time safe (preallocated row, CsvRecorder::record).
  auto record = [&](std::uint64_t k, double step_status) {
    if (!recorder) return;
    std::size_t i = 0;
    row[i++] = static_cast<double>(k);
    row[i++] = step_status;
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
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      const msg::Wrench& w = status.contact_wrenches()[c];
      for (double x : {w.force().x(), w.force().y(), w.force().z(), w.torque().x(), w.torque().y(), w.torque().z()}) {
        row[i++] = x;
      }
      row[i++] = status.contact_active()[c] ? 1.0 : 0.0;
    }
    recorder->record(row);
  };
  // Health message: short literals (fit std::string's small buffer: no allocation per loop).
  const char* stage_message = "";

  auto publish = [&] {
    status_writer->write(status);
    command_writer->write(command);
  };
  // Zero torques, damping mode; the status says why through qp_status.
  auto commandDamping = [&](msg::QpStatus qp_status) {
    command.torque().assign(n, 0.0);
    command.damping().assign(safe_damping.data(), safe_damping.data() + n);
    command.mode(msg::COMMAND_DAMPING);
    status.qp_status(qp_status);
    status.qp_iterations(0);
    status.qp_solve_time_us(0.0);
    status.torque_saturated().assign(n, false);
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      setWrench(status.contact_wrenches()[c], model::Vector6d::Zero());
      status.contact_active()[c] = false;
    }
    setWrench(status.com_wrench_desired(), model::Vector6d::Zero());
    setWrench(status.com_wrench_achieved(), model::Vector6d::Zero());
  };

  auto on_wake = [&] {
    const bool fresh = motion.drain();
    estimate.drain();
    if (!motion.has()) return;
    const std::uint64_t k = motion.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (!fresh) return;
      publish();
      return;
    }
    if (!progress.isNew(k)) return;
    if (o.mode == RunMode::Lockstep && !estimate.hasTick(k)) return;
    if (!estimate.has()) return;
    const auto t0 = monotonicNs();
    const auto& e = estimate.latest();
    const auto& mc = motion.latest();
    status.fallback_ticks(0);
    double step_status = 4.0;  // recording code, see the file comment
    if (!e.valid()) {
      // No QP on an unconverged estimate (the estimator's centroidal part may not be running yet).
      if (!logged_invalid_estimate) {
        std::cerr << "wbc: EstimatedState.valid is false: commanding joint damping, QP not run\n";
        logged_invalid_estimate = true;
      }
      commandDamping(msg::QP_NOT_RUN);
      stage_message = "no estimate";
    } else if (e.joint_position().size() != n || e.joint_velocity().size() != n) {
      if (!logged_bad_sizes) {
        std::cerr << "wbc: EstimatedState carries " << e.joint_position().size() << "/"
                  << e.joint_velocity().size() << " joint positions/velocities, the robot has " << n
                  << ": commanding joint damping\n";
        logged_bad_sizes = true;
      }
      commandDamping(msg::QP_NOT_RUN);
      stage_message = "bad joint count";
    } else {
      node::toModelState(e, in.q, in.v);  // sizes checked above
      in.com_position_cmd = node::toEigen(mc.com_position_cmd());
      in.com_velocity_cmd = node::toEigen(mc.com_velocity_cmd());
      in.com_acceleration_cmd = node::toEigen(mc.com_acceleration_cmd());
      in.waist_orientation_cmd = node::toEigen(mc.waist_orientation_cmd());
      in.waist_angular_velocity_cmd = node::toEigen(mc.waist_angular_velocity_cmd());
      for (std::size_t a = 0; a < 3; ++a) in.com_impedance_mask[a] = mc.com_impedance_mask()[a];
      for (std::size_t c = 0; c < kNumContacts; ++c) in.active_contacts[c] = mc.active_contacts()[c];
      if (mc.joint_position_cmd().size() == n && mc.joint_velocity_cmd().size() == n) {
        for (std::size_t j = 0; j < n; ++j) {
          in.joint_position_cmd[static_cast<Eigen::Index>(j)] = mc.joint_position_cmd()[j];
          in.joint_velocity_cmd[static_cast<Eigen::Index>(j)] = mc.joint_velocity_cmd()[j];
        }
      } else {
        // No joint command: hold the current posture of the free joints (stiffness inactive, damping on).
        if (!logged_no_joint_cmd) {
          std::cerr << "wbc: MotionCommand has no " << n
                    << "-joint position/velocity command: free joints hold their current position\n";
          logged_no_joint_cmd = true;
        }
        in.joint_position_cmd = in.q.tail(static_cast<Eigen::Index>(n));
        in.joint_velocity_cmd.setZero();
      }

      const wbc::WbcStepStatus st = controller.step(in, res);
      const bool ok = st == wbc::WbcStepStatus::kOk || st == wbc::WbcStepStatus::kFallback;
      step_status = static_cast<double>(st);
      if (ok) {
        command.torque().assign(res.tau.data(), res.tau.data() + n);
        command.damping().assign(safe_damping.data(), safe_damping.data() + n);
        command.mode(msg::COMMAND_TORQUE);
        status.qp_status(toMsg(res.qp_status));
        status.qp_iterations(static_cast<std::uint32_t>(res.qp_iterations));
        status.qp_solve_time_us(res.qp_solve_time_us);
        status.torque_saturated().resize(n);
        for (std::size_t j = 0; j < n; ++j) status.torque_saturated()[j] = res.torque_saturated[j] != 0;
        for (std::size_t c = 0; c < kNumContacts; ++c) {
          setWrench(status.contact_wrenches()[c], res.contact_wrenches[c]);
          status.contact_active()[c] = res.contact_in_qp[c];
        }
        setWrench(status.com_wrench_desired(), res.com_wrench_desired);
        setWrench(status.com_wrench_achieved(), res.com_wrench_achieved);
        stage_message = st == wbc::WbcStepStatus::kOk ? "" : "qp fallback";
      } else {
        if (!logged_failure) {
          std::cerr << "wbc: controller " << wbc::to_string(st) << " (QP " << qp::to_string(res.qp_status)
                    << ") at tick " << k << ": commanding joint damping until restarted\n";
          logged_failure = true;
        }
        commandDamping(
            res.qp_run ? toMsg(res.qp_status)
                       : (st == wbc::WbcStepStatus::kInvalidInput ? msg::QP_INVALID_INPUT : msg::QP_NOT_RUN));
        setWrench(status.com_wrench_desired(), res.com_wrench_desired);
        stage_message = st == wbc::WbcStepStatus::kInvalidInput ? "invalid input" : "failed: damping";
      }
      status.fallback_ticks(static_cast<std::uint32_t>(res.fallback_ticks));
    }
    node::carryHeader(mc.header(), status.header());
    node::carryHeader(mc.header(), command.header());
    publish();
    record(k, step_status);
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
  };
  node::runStageLoop(
      rt, progress, on_wake, [](const msg::OperatorRequest&) {},
      [&] {
        node::StageReport r;
        r.message = stage_message;
        return r;
      },
      std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("wbc", argc, argv, false, run);
}
