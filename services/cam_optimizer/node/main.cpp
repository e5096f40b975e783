// cam_optimizer node: PlannerCommand(k) + EstimatedState(k) -> MotionCommand(k), through
// toro::cam::MotionOptimizer (the whole-body motion optimizer of the CAM, paper §II-C (8)-(10), (19);
// see toro/cam_optimizer/optimizer.hpp for what each MotionCommand field holds and the statuses).
// Configuration: --config FILE, else services/cam_optimizer/config/optimizer.yaml (one file for every
// scenario; --scenario is not used). Bad configuration: exit code 2 with the file, key and line.
// Recording (with --run-dir): <run_dir>/recording/cam.csv, one row per computed tick, simulation-time
// values only (lockstep runs are bit-reproducible). Health: totals of fallbacks and failures.
#include <array>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <toro/model/model.hpp>

#include "toro/cam_optimizer/optimizer.hpp"
#include "toro/node/eigen_convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/recording/csv_recorder.hpp"

namespace {
using namespace toro;
static_assert(static_cast<int>(msg::PHASE_IDLE) == static_cast<int>(cam::Phase::kIdle) &&
              static_cast<int>(msg::PHASE_PUSH) == static_cast<int>(cam::Phase::kPush) &&
              static_cast<int>(msg::PHASE_ABORT) == static_cast<int>(cam::Phase::kAbort));
static_assert(static_cast<int>(msg::MOTION_OPTIMAL) == static_cast<int>(cam::MotionStatus::kOptimal) &&
              static_cast<int>(msg::MOTION_FAILED) == static_cast<int>(cam::MotionStatus::kFailed));

using node::set;
using node::toEigen;

// PlannerCommand (+ the EstimatedState of the tick, nullptr if none) -> library input. Real-time safe.
void toInput(const msg::PlannerCommand& p, const msg::EstimatedState* e, cam::MotionInput& in) {
  in.time = p.header().time();
  in.phase = static_cast<cam::Phase>(p.phase());  // same enumerator order (see optimizer.hpp)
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

// Library output -> MotionCommand (header and phase are the caller's). Real-time safe (reserved sequences).
void toMsg(const cam::MotionOutput& r, msg::MotionCommand& out) {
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

// Columns of cam.csv (see the file comment), and one row of it. fillRow is real-time safe.
std::vector<std::string> columns() {
  std::istringstream names(
      "tick time phase status qp_variables cam_ref_x cam_ref_y cam_ref_z cam_achieved_x cam_achieved_y "
      "cam_achieved_z waist_cmd_qx waist_cmd_qy waist_cmd_qz waist_cmd_qw waist_omega_cmd_x "
      "waist_omega_cmd_y "
      "waist_omega_cmd_z r_elbow_cmd l_elbow_cmd r_shoulder_pitch_cmd l_shoulder_pitch_cmd "
      "fallback_consecutive");
  return {std::istream_iterator<std::string>(names), std::istream_iterator<std::string>()};
}
void fillRow(std::uint64_t k, const msg::PlannerCommand& p, const cam::MotionOutput& r,
             const std::array<Eigen::Index, 4>& arm_joints, std::vector<double>& row) {
  std::size_t i = 0;
  for (double v : {static_cast<double>(k), p.header().time(), static_cast<double>(p.phase()),
                   static_cast<double>(r.status), static_cast<double>(r.qp_variables)}) {
    row[i++] = v;
  }
  for (const Eigen::Vector3d* v : {&r.cam_ref, &r.cam_achieved}) {
    for (int a = 0; a < 3; ++a) row[i++] = (*v)[a];
  }
  for (int a = 0; a < 4; ++a) row[i++] = r.waist_orientation.coeffs()[a];  // x, y, z, w
  for (int a = 0; a < 3; ++a) row[i++] = r.waist_angular_velocity[a];
  for (Eigen::Index j : arm_joints) row[i++] = r.joint_position[j];
  row[i] = static_cast<double>(r.fallback_consecutive);
}

int run(const NodeOptions& o) {
  // Start-up (may throw: bad URDF, bad configuration -> exit code 2 with the message).
  const model::Model model = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  const std::string config_path =
      o.config.empty() ? std::string(TORO_CAM_CONFIG_DIR) + "/optimizer.yaml" : o.config;
  cam::MotionOptimizer optimizer(model, cam::loadOptimizerConfigFile(config_path));
  std::cerr << "cam_optimizer: CAM motion optimizer (8)-(10), (19), config " << config_path
            << (optimizer.config().enabled ? "" : " (DISABLED: pass-through)") << "\n";

  node::Runtime rt(o);
  node::Input<msg::PlannerCommand> plan(rt, dds::topics::kPlannerCommand);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer =
      rt.participant().makeWriter<msg::MotionCommand>(dds::topics::kMotionCommand, rt.periodicProfile());
  cam::MotionInput in;
  cam::MotionOutput res;
  msg::MotionCommand out;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  std::unique_ptr<recording::CsvRecorder> recorder;
  const std::vector<std::string> cols = columns();
  std::vector<double> row(cols.size(), 0.0);
  if (!o.run_dir.empty()) {
    std::filesystem::create_directories(o.run_dir + "/recording");
    recorder = std::make_unique<recording::CsvRecorder>(o.run_dir + "/recording/cam.csv", cols, 1u << 20);
  }
  std::array<Eigen::Index, 4> arm_joints{};
  for (std::size_t i = 0; const char* n : {"r_elbow", "l_elbow", "r_shoulder_pitch", "l_shoulder_pitch"}) {
    arm_joints[i++] = model.jointId(n);
  }

  cam::MotionNote last_note = cam::MotionNote::kNone;  // of the last fallback (health message)
  auto on_wake = [&] {
    const bool fresh = plan.drain();
    estimate.drain();
    if (!plan.has()) return;
    const std::uint64_t k = plan.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (fresh) writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    // Lockstep: the estimate of the same tick must be there (it was published before the plan).
    if (o.mode == RunMode::Lockstep && !estimate.hasTick(k)) return;
    const auto t0 = monotonicNs();
    const auto& p = plan.latest();
    toInput(p, estimate.has() ? &estimate.latest() : nullptr, in);
    optimizer.step(in, res);
    if (res.status == cam::MotionStatus::kFallback || res.status == cam::MotionStatus::kFailed)
      last_note = res.note;
    toMsg(res, out);
    out.phase(p.phase());
    node::carryHeader(p.header(), out.header());
    writer->write(out);
    if (recorder) {
      fillRow(k, p, res, arm_joints, row);
      recorder->record(row);
    }
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
  };
  node::runStageLoop(
      rt, progress, on_wake, [](const msg::OperatorRequest&) {},
      [&] {
        node::StageReport r;
        if (res.fallback_total > 0 || res.failed_total > 0) {
          r.message = "fallbacks " + std::to_string(res.fallback_total) + " (failed " +
                      std::to_string(res.failed_total) + ", now " + std::to_string(res.fallback_consecutive) +
                      " consecutive, last: " + cam::to_string(last_note) + ")";
        }
        return r;
      },
      std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return toro::node::runMain("cam_optimizer", argc, argv, false, run);
}
