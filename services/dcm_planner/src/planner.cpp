#include "toro/dcm_planner/planner.hpp"

#include <algorithm>
#include <cmath>

namespace toro::planning {
namespace {

bool finite(const Vec3& v) noexcept {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const Quat& q) noexcept {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

bool usable(const PlannerInput& in) noexcept {
  if (!std::isfinite(in.time) || !finite(in.com) || !finite(in.base_orientation)) return false;
  if (in.num_joints != kNumJoints) return false;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(in.q[j])) return false;
  }
  return true;
}

// Heading of the pelvis x axis about the world z axis [rad].
double yawOf(const Quat& q) noexcept {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

}  // namespace

const char* toString(Phase p) noexcept {
  switch (p) {
    case Phase::Idle:
      return "IDLE";
    case Phase::Stand:
      return "STAND";
    case Phase::Push:
      return "PUSH";
    case Phase::Rise:
      return "RISE";
    case Phase::Abort:
      return "ABORT";
  }
  return "?";
}

void QuinticSegment::sample(double t, Vec3& p, Vec3& v, Vec3& a) const noexcept {
  const double tau = std::clamp((t - t0) / duration, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  const double s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  const double ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / duration;
  const double dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (duration * duration);
  const Vec3 d{goal.x - start.x, goal.y - start.y, goal.z - start.z};
  p = {start.x + d.x * s, start.y + d.y * s, start.z + d.z * s};
  v = {d.x * ds, d.y * ds, d.z * ds};
  a = {d.x * dds, d.y * dds, d.z * dds};
}

PhasePlanner::PhasePlanner(const PlannerConfig& config) : config_(config) {
  if (!(config_.transition_time > 0.0) || !std::isfinite(config_.transition_time) ||
      !(config_.target_height >= 0.0) || !std::isfinite(config_.target_x) ||
      !std::isfinite(config_.target_y) || !std::isfinite(config_.target_height)) {
    throw std::invalid_argument("PhasePlanner: configuration from " + config_.source + " out of range");
  }
}

void PhasePlanner::step(const PlannerInput& in, PlannerOutput& out) noexcept {
  if (!started_) {
    out = PlannerOutput{};
    out.phase = Phase::Idle;
    out.active_contacts = config_.contacts;
    if (!in.estimate_valid) {
      last_ = out;
      return;
    }
    if (!usable(in)) {
      ++rejected_;
      last_ = out;
      return;
    }
    // First valid tick: latch the start of the stand behaviour.
    started_ = true;
    t0_ = in.time;
    segment_.start = in.com;
    segment_.t0 = in.time;
    segment_.duration = config_.transition_time;
    if (config_.stand_mode == StandMode::kTransition) {
      segment_.goal = {config_.target_x, config_.target_y,
                       config_.target_height > 0 ? config_.target_height : in.com.z};
    } else {
      segment_.goal = in.com;
    }
    if (config_.stand_mode == StandMode::kTransition) {
      const double yaw = yawOf(in.base_orientation);
      waist_ref_ = {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
    } else {
      // Hold the whole posture, the pelvis's lean included: an upright reference would make the waist
      // spring pull a robot leaning on a wall (pelvis pitched ~45 deg) off its hands.
      const Quat& b = in.base_orientation;
      const double norm = std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z + b.w * b.w);
      waist_ref_ = {b.x / norm, b.y / norm, b.z / norm, b.w / norm};
    }
    num_joints_ = in.num_joints;
    q0_ = in.q;
  }
  if (aborted_ || !in.estimate_valid) {
    aborted_ = true;
    out = last_;
    out.phase = Phase::Abort;
    last_ = out;
    return;
  }
  if (!std::isfinite(in.time)) {
    ++rejected_;
    out = last_;
    return;
  }
  out.phase = Phase::Stand;
  out.active_contacts = config_.contacts;
  segment_.sample(in.time, out.com_position_ref, out.com_velocity_ref, out.com_acceleration_ref);
  out.com_impedance_mask = {true, true, true};
  out.waist_orientation_ref = waist_ref_;
  out.waist_angular_velocity_ref = {};
  out.cam_ref = {};
  out.cam_rate_ref = {};
  out.num_joints = num_joints_;
  out.joint_position_ref = q0_;
  last_ = out;
}

}  // namespace toro::planning
