// cam_optimizer node: PlannerCommand(k) + EstimatedState(k) -> MotionCommand(k). The estimate is joined
// by tick already (the CAM optimisation will need q for A-bar); the step is a pass-through for now, see
// toro/cam_optimizer/optimizer.hpp.
#include <iostream>

#include "toro/cam_optimizer/optimizer.hpp"
#include "toro/node/convert.hpp"
#include "toro/node/stage.hpp"

namespace {
using namespace toro;

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::PlannerCommand> plan(rt, dds::topics::kPlannerCommand);
  node::Input<msg::EstimatedState> estimate(rt, dds::topics::kEstimatedState);
  auto writer = rt.participant().makeWriter<msg::MotionCommand>(dds::topics::kMotionCommand, rt.periodicProfile());
  cam::MotionOptimizer optimizer;
  cam::MotionReference ref;
  cam::MotionCommand cmd;
  msg::MotionCommand out;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  std::cerr << "cam_optimizer: PASS-THROUGH of the planner's references (CAM optimisation not implemented yet)\n";

  auto on_wake = [&] {
    const bool fresh = plan.drain();
    estimate.drain();
    if (!plan.has()) return;
    const std::uint64_t k = plan.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (!fresh) return;
      writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    // Lockstep: the estimate of the same tick must be there (it was published before the plan).
    if (o.mode == RunMode::Lockstep && !estimate.hasTick(k)) return;
    const auto t0 = monotonicNs();
    const auto& p = plan.latest();
    for (std::size_t c = 0; c < kNumContacts; ++c) ref.active_contacts[c] = p.active_contacts()[c];
    ref.com_position = node::toVec3(p.com_position_ref());
    ref.com_velocity = node::toVec3(p.com_velocity_ref());
    ref.com_acceleration = node::toVec3(p.com_acceleration_ref());
    for (std::size_t a = 0; a < 3; ++a) ref.com_impedance_mask[a] = p.com_impedance_mask()[a];
    ref.waist_orientation = node::toQuat(p.waist_orientation_ref());
    ref.waist_angular_velocity = node::toVec3(p.waist_angular_velocity_ref());
    ref.cam_ref = node::toVec3(p.cam_ref());
    ref.num_joints = std::min<std::size_t>(p.joint_position_ref().size(), kNumJoints);
    std::copy_n(p.joint_position_ref().begin(), ref.num_joints, ref.joint_position.begin());
    optimizer.step(ref, cmd);
    out.phase(p.phase());
    for (std::size_t c = 0; c < kNumContacts; ++c) out.active_contacts()[c] = cmd.reference.active_contacts[c];
    node::set(out.com_position_cmd(), cmd.reference.com_position);
    node::set(out.com_velocity_cmd(), cmd.reference.com_velocity);
    node::set(out.com_acceleration_cmd(), cmd.reference.com_acceleration);
    for (std::size_t a = 0; a < 3; ++a) out.com_impedance_mask()[a] = cmd.reference.com_impedance_mask[a];
    node::set(out.waist_orientation_cmd(), cmd.reference.waist_orientation);
    node::set(out.waist_angular_velocity_cmd(), cmd.reference.waist_angular_velocity);
    out.joint_position_cmd().assign(cmd.reference.joint_position.begin(),
                                    cmd.reference.joint_position.begin() + static_cast<std::ptrdiff_t>(ref.num_joints));
    out.joint_velocity_cmd().assign(cmd.joint_velocity.begin(),
                                    cmd.joint_velocity.begin() + static_cast<std::ptrdiff_t>(ref.num_joints));
    node::set(out.cam_ref(), cmd.reference.cam_ref);
    node::set(out.cam_achieved(), cmd.cam_achieved);
    out.status(cmd.optimized ? msg::MOTION_OPTIMAL : msg::MOTION_PASSTHROUGH);
    node::carryHeader(p.header(), out.header());
    writer->write(out);
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
  };
  node::runStageLoop(rt, progress, on_wake, [](const msg::OperatorRequest&) {},
                     [] { return node::StageReport{}; }, std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) { return toro::node::runMain("cam_optimizer", argc, argv, false, run); }
