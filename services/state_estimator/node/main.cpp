// state_estimator node: RobotState(k) [+ WbcStatus(k-1)] -> EstimatedState(k).
// In lockstep the step of tick k waits (bounded) for the wbc's status of tick k-1, which the CoM observer
// (23)-(24) will consume, so that runs stay deterministic; in realtime it uses the newest status.
// See toro/state_estimator/estimator.hpp for what is not estimated yet.
#include <iostream>

#include "toro/node/stage.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace {
using namespace toro;

constexpr std::int64_t kWbcStatusWaitNs = 50'000'000;  // lockstep: longest wait for WbcStatus(k-1)

void toFrame(const msg::RobotState& s, estimation::SensorFrame& f) noexcept {
  f.time = s.header().time();
  f.num_joints = std::min<std::size_t>(s.joint_position().size(), kNumJoints);
  for (std::size_t i = 0; i < f.num_joints; ++i) {
    f.q[i] = s.joint_position()[i];
    f.qd[i] = i < s.joint_velocity().size() ? s.joint_velocity()[i] : 0.0;
    f.tau[i] = i < s.joint_torque().size() ? s.joint_torque()[i] : 0.0;
  }
  const auto& o = s.imu().orientation();
  f.imu_orientation = {o.x(), o.y(), o.z(), o.w()};
  const auto& w = s.imu().angular_velocity();
  f.imu_angular_velocity = {w.x(), w.y(), w.z()};
  const auto& a = s.imu().linear_acceleration();
  f.imu_linear_acceleration = {a.x(), a.y(), a.z()};
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const auto& fc = s.contacts()[c].measured_wrench().force();
    f.contact_force[c] = {fc.x(), fc.y(), fc.z()};
  }
}

void set(msg::Vector3& v, const estimation::Vec3& e) noexcept {
  v.x(e.x);
  v.y(e.y);
  v.z(e.z);
}

void fromEstimate(const estimation::EstimateFrame& e, msg::EstimatedState& out) noexcept {
  out.joint_position().assign(e.q.begin(), e.q.begin() + static_cast<std::ptrdiff_t>(e.num_joints));
  out.joint_velocity().assign(e.qd.begin(), e.qd.begin() + static_cast<std::ptrdiff_t>(e.num_joints));
  out.base_orientation().x(e.base_orientation.x);
  out.base_orientation().y(e.base_orientation.y);
  out.base_orientation().z(e.base_orientation.z);
  out.base_orientation().w(e.base_orientation.w);
  set(out.base_angular_velocity(), e.base_angular_velocity);
  set(out.base_position(), e.base_position);
  set(out.base_linear_velocity(), e.base_linear_velocity);
  set(out.com_position(), e.com);
  set(out.com_velocity(), e.com_velocity);
  set(out.com_acceleration(), e.com_acceleration);
  set(out.dcm(), e.dcm);
  set(out.vrp(), e.vrp);
  set(out.centroidal_angular_momentum(), e.cam);
  for (std::size_t c = 0; c < kNumContacts; ++c) out.contact_states()[c] = e.contact[c];
  out.valid(e.centroidal_valid);
}

int run(const NodeOptions& o) {
  node::Runtime rt(o);
  node::Input<msg::RobotState> robot(rt, dds::topics::kRobotState);
  node::Input<msg::WbcStatus> wbc(rt, dds::topics::kWbcStatus);
  auto writer = rt.participant().makeWriter<msg::EstimatedState>(dds::topics::kEstimatedState, rt.periodicProfile());
  estimation::StateEstimator estimator(estimation::StateEstimator::Config{});
  estimation::SensorFrame frame;
  estimation::EstimateFrame estimate;
  msg::EstimatedState out;
  node::reserveJointSequences(out);
  node::TickProgress progress;
  std::uint64_t steps_without_wbc = 0;
  std::int64_t waiting_since = 0;
  bool waiting = false;
  std::cerr << "state_estimator: centroidal estimation (CoM observer, DCM, VRP, CAM) not implemented yet\n";

  auto on_wake = [&] {
    const bool fresh = robot.drain();
    wbc.drain();
    if (!robot.has()) return;
    const std::uint64_t k = robot.tick();
    if (progress.isRepeat(k)) {  // a re-sent tick: answer again, downstream may have missed it
      if (!fresh) return;
      writer->write(out);
      return;
    }
    if (!progress.isNew(k)) return;
    if (o.mode == RunMode::Lockstep && k > 0 && !(wbc.has() && wbc.tick() + 1 >= k)) {
      if (!waiting) {
        waiting = true;
        waiting_since = monotonicNs();
      }
      if (monotonicNs() - waiting_since < kWbcStatusWaitNs) return;
      ++steps_without_wbc;
    }
    waiting = false;
    const auto t0 = monotonicNs();
    toFrame(robot.latest(), frame);
    estimator.step(frame, estimate);
    fromEstimate(estimate, out);
    node::carryHeader(robot.latest().header(), out.header());
    writer->write(out);
    rt.stepStats().record(monotonicNs() - t0);
    progress.done(k);
  };
  node::runStageLoop(rt, progress, on_wake, [](const msg::OperatorRequest&) {}, [&] {
    return node::StageReport{0, "steps without WbcStatus(k-1): " + std::to_string(steps_without_wbc)};
  }, std::chrono::milliseconds(5));
  return 0;
}
}  // namespace

int main(int argc, char** argv) { return toro::node::runMain("state_estimator", argc, argv, false, run); }
