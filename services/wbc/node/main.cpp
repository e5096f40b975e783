// wbc node: EstimatedState(k) + MotionCommand(k) -> WbcStatus(k), JointCommand(k). WbcStatus is written
// first: the estimator of tick k+1 waits for it, and the bridge starts tick k+1 on the JointCommand.
// The controller is a PLACEHOLDER for now, see toro/wbc/controller.hpp.
#include <iostream>

#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"
#include "toro/wbc/controller.hpp"

namespace {
using namespace toro;

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  node::Input<msg::MotionCommand> motion(rt, dds::topics::kMotionCommand);
  auto command_writer = rt.participant().makeWriter<msg::JointCommand>(dds::topics::kJointCommand, rt.periodicProfile());
  auto status_writer = rt.participant().makeWriter<msg::WbcStatus>(dds::topics::kWbcStatus, rt.periodicProfile());
  constexpr double kPlaceholderDamping = 5.0;  // [N m s/rad]
  wbc::DampingPlaceholderController controller(kPlaceholderDamping);
  wbc::WbcInput in;
  wbc::WbcOutput res;
  msg::JointCommand command;
  msg::WbcStatus status;
  node::reserveJointSequences(command);
  node::reserveJointSequences(status);
  node::TickProgress progress;
  std::cerr << "wbc: PLACEHOLDER joint damping (passivity-based QP controller not implemented yet)\n";

  auto publish = [&] {
    status_writer->write(status);
    command_writer->write(command);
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
    in.num_joints = std::min<std::size_t>(e.joint_velocity().size(), kNumJoints);
    std::copy_n(e.joint_position().begin(), std::min(in.num_joints, e.joint_position().size()), in.q.begin());
    std::copy_n(e.joint_velocity().begin(), in.num_joints, in.qd.begin());
    controller.step(in, res);
    command.torque().assign(res.torque.begin(), res.torque.begin() + static_cast<std::ptrdiff_t>(res.num_joints));
    command.damping().assign(res.num_joints, controller.damping());
    command.mode(msg::COMMAND_TORQUE);
    status.qp_status(res.qp_run ? msg::QP_OPTIMAL : msg::QP_NOT_RUN);
    status.qp_iterations(0);
    status.torque_saturated().assign(res.num_joints, false);
    node::carryHeader(motion.latest().header(), status.header());
    node::carryHeader(motion.latest().header(), command.header());
    publish();
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
  };
  node::runStageLoop(rt, progress, on_wake, [](const msg::OperatorRequest&) {},
                     [] { return node::StageReport{}; }, std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) { return toro::node::runMain("wbc", argc, argv, false, run); }
