#include "toro/dcm_planner/planner.hpp"

#include <algorithm>
#include <cmath>

#include "toro/core/enum_table.hpp"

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

// Upright (no roll, no pitch) with the heading of q.
Quat uprightWithHeadingOf(const Quat& q) noexcept {
  const double yaw = yawOf(q);
  return {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
}

}  // namespace

const char* toString(Phase p) noexcept {
  return core::enumEntry<Phase::kAbort>(p, {"IDLE", "HOLD", "PUSH", "RISE", "STANDING", "ABORT"}, "?");
}

const char* toString(SwitchCause c) noexcept {
  return core::enumEntry<SwitchCause::kPushTimeout>(
      c, {"not_reached", "dcm_condition", "fixed_time", "push_timeout"}, "?");
}

const char* toString(DetachCause c) noexcept {
  return core::enumEntry<DetachCause::kSwitch>(c, {"not_yet", "singularity", "switch"}, "?");
}

const char* toString(StartVerdict v) noexcept {
  return core::enumEntry<StartVerdict::kNoStandUp>(
      v,
      {"accepted", "refused: not in HOLD", "refused: the estimate is not valid",
       "refused: no stand-up configured for this scenario"},
      "?");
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

namespace {

constexpr std::size_t kRightElbow = 16, kLeftElbow = 22;  // kJointNames indices
constexpr std::size_t kRightArmFirst = 13, kLeftArmFirst = 19, kArmJoints = 6;

Quat mul(const Quat& a, const Quat& b) noexcept {
  return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}
Quat conj(const Quat& q) noexcept {
  return {-q.x, -q.y, -q.z, q.w};
}
Quat normalized(const Quat& q) noexcept {
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return {q.x / n, q.y / n, q.z / n, q.w / n};
}
// Quintic time scaling s(τ) with zero rate and curvature at both ends, and ds/dt.
void timeScaling(double t, double t0, double T, double& s, double& ds) noexcept {
  const double tau = std::clamp((t - t0) / T, 0.0, 1.0);
  const double t2 = tau * tau;
  s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2);
  ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T;
}

}  // namespace

PhasePlanner::PhasePlanner(const PlannerConfig& config) : config_(config), cam_law_(config.standup.cam) {
  const StandUpConfig& u = config_.standup;
  if (!(config_.transition_time > 0.0) || !std::isfinite(config_.transition_time) ||
      !(config_.target_height >= 0.0) || !std::isfinite(config_.target_x) ||
      !std::isfinite(config_.target_y) || !std::isfinite(config_.target_height)) {
    throw std::invalid_argument("PhasePlanner: configuration from " + config_.source + " out of range");
  }
  if (u.enabled && (!(u.horizon > 0) || !(u.rise_duration > 0) || !(u.upright_time > 0) ||
                    !(u.arm_time > 0) || !(u.push_ramp_time > 0) || !(u.mass > 0) ||
                    !(u.min_height < u.max_height) || !(u.cam.x_th < u.cam.x_cor - u.cam.x_off))) {
    throw std::invalid_argument("PhasePlanner: stand-up configuration from " + config_.source +
                                " out of range");
  }
  contacts_ = config_.contacts;
}

StartVerdict PhasePlanner::requestStart() noexcept {
  StartVerdict v = StartVerdict::kAccepted;
  if (!config_.standup.enabled) {
    v = StartVerdict::kNoStandUp;
  } else if (phase_ != Phase::kHold || start_requested_) {
    v = StartVerdict::kNotHolding;
  } else if (!estimate_valid_) {
    v = StartVerdict::kInvalidEstimate;
  }
  if (v == StartVerdict::kAccepted) {
    start_requested_ = true;
  } else {
    ++refused_starts_;
  }
  return v;
}

void PhasePlanner::startPush(const PlannerInput& in) noexcept {
  phase_ = Phase::kPush;
  command_time_ = in.time;
  // eq. (11): push toward the feet, against the side the CoM starts on.
  push_direction_ = in.com.x > 0 ? -1.0 : (in.com.x < 0 ? 1.0 : 0.0);
  // Pendulum about the origin of {I} (middle of the feet on the ground), fixed at the command, eq. (12).
  pendulum_length_ = std::hypot(in.com.x, in.com.z);
  last_push_acc_ = held_push_acc_ = 0.0;
  push_held_ = false;
  saturation_count_ = 0;
  last_pendulum_ = pendulumHeight(pendulum_length_, in.com.x, in.com_velocity.x, 0.0);
  waist_start_ = waist_ref_;
  waist_upright_ = uprightWithHeadingOf(waist_ref_);
}

void PhasePlanner::detachHands(const PlannerInput& in, DetachCause cause) noexcept {
  if (detach_time_ >= 0 || !(contacts_[2] || contacts_[3])) return;
  contacts_[2] = contacts_[3] = false;
  detach_time_ = in.time;
  detach_cause_ = cause;
  arm_start_ = in.q;
}

void PhasePlanner::startRise(const PlannerInput& in) noexcept {
  const StandUpConfig& u = config_.standup;
  phase_ = Phase::kRise;
  switch_time_ = in.time;
  detachHands(in, DetachCause::kSwitch);
  const double alpha = switchAlpha(in.dcm_time_constant, u.horizon);
  double zf = std::isfinite(alpha) ? riseHeight(in.dcm.z, in.vrp.z, alpha) : u.max_height;  // eq. (18)
  if (!std::isfinite(zf)) zf = u.max_height;
  z_final_ = std::clamp(zf, u.min_height, u.max_height);
  rise_[0].plan(in.time, u.rise_duration, in.com.x, in.com_velocity.x, last_push_acc_, 0.0);
  rise_[1].plan(in.time, u.rise_duration, 0.0, 0.0, 0.0, 0.0);
  rise_[2].plan(in.time, u.rise_duration, last_pendulum_.z, last_pendulum_.zd, last_pendulum_.zdd, z_final_);
  cam_law_.reset();
}

void PhasePlanner::waistReference(double t, PlannerOutput& out) const noexcept {
  if (command_time_ < 0) {
    out.waist_orientation_ref = waist_ref_;
    out.waist_angular_velocity_ref = {};
    return;
  }
  // Slerp from the start lean to upright: q(s) = q0 exp(s θ n / 2), ω = R0 n θ ṡ (world).
  Quat d = mul(conj(waist_start_), waist_upright_);
  if (d.w < 0) d = {-d.x, -d.y, -d.z, -d.w};
  const double sn = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  const double theta = 2.0 * std::atan2(sn, d.w);
  double s = 0, ds = 0;
  timeScaling(t, command_time_, config_.standup.upright_time, s, ds);
  if (sn < 1e-12) {
    out.waist_orientation_ref = waist_start_;
    out.waist_angular_velocity_ref = {};
    return;
  }
  const Vec3 n{d.x / sn, d.y / sn, d.z / sn};
  const double h = 0.5 * s * theta;
  out.waist_orientation_ref = normalized(
      mul(waist_start_, Quat{n.x * std::sin(h), n.y * std::sin(h), n.z * std::sin(h), std::cos(h)}));
  const Vec3 nw = rotate(waist_start_, n);
  out.waist_angular_velocity_ref = {nw.x * theta * ds, nw.y * theta * ds, nw.z * theta * ds};
}

void PhasePlanner::armReferences(double t, PlannerOutput& out) const noexcept {
  out.joint_position_ref = q0_;
  out.joint_velocity_ref.fill(0.0);
  if (detach_time_ < 0) return;
  double s = 0, ds = 0;
  timeScaling(t, detach_time_, config_.standup.arm_time, s, ds);
  for (std::size_t first : {kRightArmFirst, kLeftArmFirst}) {
    for (std::size_t k = 0; k < kArmJoints; ++k) {
      const std::size_t j = first + k;
      const double d = config_.standup.arm_posture[k] - arm_start_[j];
      out.joint_position_ref[j] = arm_start_[j] + s * d;
      out.joint_velocity_ref[j] = ds * d;
    }
  }
}

void PhasePlanner::switchDiagnostics(const PlannerInput& in, PlannerOutput& out) const noexcept {
  const StandUpConfig& u = config_.standup;
  out.horizon = u.horizon;
  out.alpha = switchAlpha(in.dcm_time_constant, u.horizon);
  if (!std::isfinite(out.alpha)) out.alpha = 0.0;  // no DCM time constant yet: nothing to switch on
  // v_f = (0, 0, v^z): the rise ends over the middle of the feet; only x enters eq. (17).
  out.vrp_final = {0.0, 0.0, in.vrp.z};
  out.dcm_cutoff = dcmCutoff(out.alpha, in.vrp, out.vrp_final);                  // eq. (16)
  out.condition = switchCondition(out.dcm_cutoff.x, in.dcm.x, out.vrp_final.x);  // eq. (17)
  out.elbow_angle_min = std::min(in.q[kRightElbow], in.q[kLeftElbow]);
  out.arm_singularity = out.elbow_angle_min < u.elbow_threshold;
}

bool PhasePlanner::riseSettled(const PlannerInput& in) const noexcept {
  const StandUpConfig& u = config_.standup;
  const double speed = std::hypot(in.com_velocity.x, in.com_velocity.y);  // horizontal: z still settles
  return in.time >= switch_time_ + u.rise_duration && std::abs(in.dcm.x) < u.cam.x_th &&
         std::hypot(in.com.x, in.com.y) < u.standing_xy_tolerance && speed < u.standing_max_speed;
}

void PhasePlanner::pushReferences(const PlannerInput& in, PlannerOutput& out) noexcept {
  const StandUpConfig& u = config_.standup;
  // Saturation (§IV-A): the achieved acceleration (the wbc's CoM wrench / m, of the previous tick's
  // command) stays short of the reference: the reference is held where it is.
  if (!push_held_) {
    const bool short_of = std::abs(in.com_acceleration.x) < std::abs(last_push_acc_) - u.saturation_tolerance;
    saturation_count_ = short_of ? saturation_count_ + 1 : 0;
    if (saturation_count_ >= u.saturation_ticks) {
      push_held_ = true;
      held_push_acc_ = last_push_acc_;
    }
  }
  const double a = push_held_ ? held_push_acc_
                              : pushAcceleration(push_direction_, u.push_acceleration, u.push_ramp_time,
                                                 in.time - command_time_);  // eq. (25)
  last_push_acc_ = a;
  last_pendulum_ = pendulumHeight(pendulum_length_, in.com.x, in.com_velocity.x, a);  // eq. (12)-(13)
  // x: null impedance (references = the estimate), feedforward from ẍ_ref; y: zero; z: the pendulum.
  out.com_position_ref = {in.com.x, 0.0, last_pendulum_.z};
  out.com_velocity_ref = {in.com_velocity.x, 0.0, last_pendulum_.zd};
  out.com_acceleration_ref = {a, 0.0, last_pendulum_.zdd};
  out.com_impedance_mask = {false, true, true};
  out.cam_ref = {};
  out.cam_rate_ref = {};
}

void PhasePlanner::riseReferences(const PlannerInput& in, double dt, PlannerOutput& out) noexcept {
  double p[3], v[3], a[3];
  for (int k = 0; k < 3; ++k) rise_[k].sample(in.time, p[k], v[k], a[k]);
  out.com_position_ref = {p[0], p[1], p[2]};
  out.com_velocity_ref = {v[0], v[1], v[2]};
  out.com_acceleration_ref = {a[0], a[1], a[2]};
  out.com_impedance_mask = {true, true, true};
  const double force_z = config_.standup.mass * (in.com_acceleration.z + kGravity);  // w_c^z
  cam_law_.step(in.dcm.x, force_z, dt);                                              // eq. (20)-(21)
  out.cam_ref = {0.0, cam_law_.momentum(), 0.0};
  out.cam_rate_ref = {0.0, cam_law_.torque(), 0.0};
}

void PhasePlanner::step(const PlannerInput& in, PlannerOutput& out) noexcept {
  const StandUpConfig& u = config_.standup;
  estimate_valid_ = in.estimate_valid && usable(in);
  if (!started_) {
    out = PlannerOutput{};
    out.phase = Phase::kIdle;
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
    // First valid tick: latch the start of the hold.
    started_ = true;
    phase_ = Phase::kHold;
    t0_ = in.time;
    last_time_ = in.time;
    segment_.start = in.com;
    segment_.t0 = in.time;
    segment_.duration = config_.transition_time;
    if (config_.stand_mode == StandMode::kTransition) {
      segment_.goal = {config_.target_x, config_.target_y,
                       config_.target_height > 0 ? config_.target_height : in.com.z};
      waist_ref_ = uprightWithHeadingOf(in.base_orientation);
    } else {
      segment_.goal = in.com;
      // Hold the whole posture, the pelvis's lean included: an upright reference would make the waist
      // spring pull a robot leaning on a wall (pelvis pitched ~45 deg) off its hands.
      waist_ref_ = normalized(in.base_orientation);
    }
    num_joints_ = in.num_joints;
    q0_ = in.q;
  }
  if (aborted_ || !in.estimate_valid) {
    aborted_ = true;
    phase_ = Phase::kAbort;
    out = last_;
    out.phase = Phase::kAbort;
    last_ = out;
    return;
  }
  if (!usable(in)) {
    ++rejected_;
    out = last_;
    return;
  }
  const double dt = std::clamp(in.time - last_time_, 0.0, 0.01);
  last_time_ = in.time;

  if (phase_ == Phase::kHold && u.enabled &&
      (start_requested_ || (u.start_time >= 0.0 && in.time >= u.start_time))) {
    start_requested_ = false;
    startPush(in);
  }
  switchDiagnostics(in, out);  // from this tick's input only: evaluated every tick, used by the switch
  if (phase_ == Phase::kPush) {
    const double elapsed = in.time - command_time_;
    if (out.arm_singularity) detachHands(in, DetachCause::kSingularity);
    const bool by_condition = u.switch_mode == SwitchMode::kDcmCondition && out.condition > 0.0;
    const bool by_time = u.switch_mode == SwitchMode::kFixedTime && elapsed >= u.fixed_switch_time;
    if (by_condition || by_time || elapsed >= u.push_max_duration) {
      switch_cause_ = by_condition ? SwitchCause::kDcmCondition
                                   : (by_time ? SwitchCause::kFixedTime : SwitchCause::kPushTimeout);
      startRise(in);
    }
  }

  out.phase = phase_;
  out.active_contacts = contacts_;
  out.num_joints = num_joints_;
  switch (phase_) {
    case Phase::kPush:
      pushReferences(in, out);
      break;
    case Phase::kRise:
    case Phase::kStanding:
      riseReferences(in, dt, out);
      if (phase_ == Phase::kRise && riseSettled(in)) {
        phase_ = Phase::kStanding;
        standing_time_ = in.time;
        out.phase = phase_;
      }
      break;
    default:
      segment_.sample(in.time, out.com_position_ref, out.com_velocity_ref, out.com_acceleration_ref);
      out.com_impedance_mask = {true, true, true};
      out.cam_ref = {};
      out.cam_rate_ref = {};
      break;
  }
  waistReference(in.time, out);
  armReferences(in.time, out);
  out.push_saturated = push_held_;
  out.cam_region = cam_law_.region();
  last_ = out;
}

}  // namespace toro::planning
