#pragma once
// dcm_planner: the stand-up phase machine (Zambella et al., RA-L 2023, §III). Knows nothing of DDS.
//
//   IDLE ──valid estimate──▶ HOLD ──start (request or standup.start_time)──▶ PUSH ──switch──▶ RISE
//                                                                   ──upright and still──▶ STANDING
//   any phase after IDLE ──estimate invalid──▶ ABORT (references frozen, latched)
//
// IDLE: no CoM task (impedance mask all false, zero references) until the state estimate is valid; at
// the first valid tick the planner latches the CoM x_0, the joint positions q_0 and the base (waist)
// orientation.
// HOLD (the former "stand" behaviour):
//   mode transition (scenario "stand"): CoM reference on a quintic from x_0 to the target x_f,
//     x_ref(t) = x_0 + (x_f - x_0) s(τ), τ = clamp((t - t0)/T, 0, 1), s = 10τ³ - 15τ⁴ + 6τ⁵,
//     with the waist orientation reference upright with the yaw ψ_0;
//   mode hold (wall, chair, hardware_like): x_ref = x_0, ẋ = ẍ = 0, waist reference = the base
//     orientation at t0 (the whole posture is held).
//   Both: impedance mask all true, CAM reference zero, joint posture reference q_0, the scenario's
//   contacts. A start request (OP_START_STANDUP) or standup.start_time ends HOLD; a start while not in
//   HOLD, on an invalid estimate or without a stand-up configuration is refused and counted.
// PUSH (§III-A), from the command time t_c:
//   x: ẍ_ref from eq. (25) with the sign from x_c at t_c; the x CoM impedance nulled (mask false,
//      position/velocity references = the current estimate); when the achieved CoM acceleration (the
//      wbc's CoM wrench / m, EstimatedState.com_acceleration) stays more than saturation_tolerance
//      below |ẍ_ref| for saturation_ticks ticks, ẍ_ref is held at its current value for the rest of the
//      push (from the first tick on: the hardware_like start, whose 50 N hands lag the ramp's steep
//      start, is held at 1.7 m/s^2; counting only after K_t let its push reach 1.6 m/s^2 achieved and
//      0.32 m/s, and the rise then fell backward) ("saturated to the current value", §IV-A).
//   z: the inverted pendulum eq. (12)-(13) about the pivot = the origin of {I} (the middle of the feet
//      on the ground, Fig. 3(a)); l = |x_c(t_c) − pivot| in the x-z plane, fixed at t_c.
//   y: zero position, velocity, acceleration (impedance on).
// Switch (§III-B), evaluated every tick from the first valid estimate on, on the estimator's DCM ξ,
// VRP v and time constant b (b = sqrt(Δz/g), Δz the average CoM height of the stand-up, set in the
// estimator's scenario file): α from switchAlpha(b, T̄), ξ_cutoff from eq. (16) with v_f = (0, 0, v^z),
// and PUSH ends when eq. (17) holds (switch.mode dcm) or at t_c + switch.fixed_time (fixed_time, the
// heuristic of the earlier energy-based method; everything else unchanged), or at the latest after
// push.max_duration (cause SWITCH_PUSH_TIMEOUT: the condition was never met).
// Hand detach: at the switch, or earlier in PUSH when an elbow angle falls below detach.elbow_threshold
// (the arm singularity of §IV-B1); the hands leave the active set (the wbc ramps their force bounds to
// zero) and their arms' posture reference moves on a quintic from the posture at the detach to
// detach.arm_posture in detach.arm_time.
// RISE (§III-C), from the switch tick t_s: z_f from eq. (18) on the DCM/VRP at t_s (clamped to
// [rise.min_height, rise.max_height]); the x, y, z references are quintic blends (QuinticBlend) from the
// state the push left — x: the estimate and ẍ_ref, z: the pendulum reference — to (0, 0, z_f) at rest
// in rise.duration, with the impedance on all axes: the references start where the push left them, so
// the impedance wrench starts at zero and no torque jumps at the switch.
// Waist: from t_c the orientation reference turns from the start lean to upright (yaw kept) along a
// quintic time scaling in waist.upright_time (the reference the CAM optimizer eq. (10) tracks).
// CAM (§III-D): l_c^ref = 0 in PUSH; in RISE and STANDING l_c,y^ref and τ_y^ref from CamReferenceLaw
// (eq. (20)-(21)) with w_c^z = m (ẍ_c^z + g) from the estimate; x and z components zero.
// STANDING: from RISE when the rise has settled — the rise blend is over, the DCM is within x_th of the
// middle of the feet (region 3 of the CAM law), the CoM within standing.xy_tolerance of (0, 0) and
// its horizontal speed below standing.max_speed — and held from then on (references unchanged);
// standingTime() reports when. The cam_optimizer then hands its waist/arm command back to these references.
// Whether the robot is upright and still is judged on the simulator's ground truth
// (deploy/report/standup_report.py and the integration tests), not here.
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "toro/core/params.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"
#include "toro/dcm_planner/standup.hpp"

namespace toro::planning {

enum class Phase { kIdle, kHold, kPush, kRise, kStanding, kAbort };
const char* toString(Phase p) noexcept;

/// Thrown for bad configuration input; what() names the source (file) and the key (with the YAML line).
using ConfigError = core::ConfigError;

enum class StandMode { kTransition, kHold };
enum class SwitchMode { kDcmCondition, kFixedTime };
/// How the push phase ended / why the hands were released (IDL SwitchCause / DetachCause).
enum class SwitchCause { kNotReached, kDcmCondition, kFixedTime, kPushTimeout };
enum class DetachCause { kNotYet, kSingularity, kSwitch };
const char* toString(SwitchCause c) noexcept;
const char* toString(DetachCause c) noexcept;

/// The stand-up section of a scenario file (`standup:`); absent = no stand-up (scenario "stand").
struct StandUpConfig {
  bool enabled = false;
  double start_time = 0.1;  // [s] sim time of the automatic start; < 0: only on OP_START_STANDUP
  double mass = 79.2;       // [kg] m of w_c^z = m (ẍ^z + g)
  // push (§III-A, eq. (25))
  double push_acceleration = 5.0;     // K [m/s^2]
  double push_ramp_time = 0.05;       // K_t [s]
  double saturation_tolerance = 0.5;  // [m/s^2]
  int saturation_ticks = 10;          // [-]
  double push_max_duration = 1.0;     // [s]
  // switch (§III-B)
  SwitchMode switch_mode = SwitchMode::kDcmCondition;
  double horizon = 0.5;            // T̄ [s]
  double fixed_switch_time = 0.3;  // [s] after the command (fixed_time mode)
  // hand detach
  double elbow_threshold = 0.6981317007977318;  // [rad] (40 deg)
  std::array<double, 6> arm_posture{};          // [rad] shoulder pitch, roll, yaw, elbow, wrist yaw, roll
  double arm_time = 1.0;                        // [s]
  // rise (§III-C)
  double rise_duration = 0.8;                 // [s]
  double min_height = 0.7, max_height = 1.0;  // [m] z_f clamp
  double upright_time = 1.0;                  // [s] waist reference lean -> upright
  CamLawConfig cam;
  // standing (the rise has settled)
  double standing_xy_tolerance = 0.02;  // [m]
  double standing_max_speed = 0.02;     // [m/s]
};

struct PlannerConfig {
  std::string source = "<defaults>";  // file path, for messages
  std::string scenario = "stand";
  std::array<bool, kNumContacts> contacts{true, true, false, false};  // kContactNames order
  StandMode stand_mode = StandMode::kTransition;
  double target_x = 0.0, target_y = 0.0;  // [m] CoM target in {I} (transition)
  double target_height = 0.0;             // [m] CoM target height; 0 = the CoM height at the first valid tick
  double transition_time = 1.0;           // [s] T of the quintic (transition), > 0
  StandUpConfig standup;

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "the planner configuration file";
  /// The configuration of a parsed file, validated. Throws ConfigError naming the file, the key and the
  /// line. Start-up only.
  static PlannerConfig fromParams(const core::Param& root);
};

/// Quintic point-to-point segment with zero velocity and acceleration at both ends. Real-time safe.
struct QuinticSegment {
  Vec3 start, goal;
  double t0 = 0, duration = 1;  // [s]
  /// Position [m], velocity [m/s], acceleration [m/s^2] at time t [s] (held at the ends outside).
  void sample(double t, Vec3& p, Vec3& v, Vec3& a) const noexcept;
};

struct PlannerInput {
  double time = 0;  // [s]
  bool estimate_valid = false;
  Vec3 com, com_velocity, com_acceleration, dcm, vrp;  // world {I}; acceleration: achieved (wbc wrench / m)
  double dcm_time_constant = 0;                        // b [s]
  Quat base_orientation;                               // pelvis (waist) in world
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{};  // [rad]
};

struct PlannerOutput {
  Phase phase = Phase::kIdle;
  std::array<bool, kNumContacts> active_contacts{};
  Vec3 com_position_ref, com_velocity_ref, com_acceleration_ref;
  std::array<bool, 3> com_impedance_mask{};
  Quat waist_orientation_ref;
  Vec3 waist_angular_velocity_ref, cam_ref, cam_rate_ref;
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> joint_position_ref{};  // [rad]
  std::array<double, kNumJoints> joint_velocity_ref{};  // [rad/s]
  // Diagnostics (SwitchDiagnostics): filled every tick.
  Vec3 dcm_cutoff, vrp_final;
  double alpha = 0, horizon = 0, condition = 0;
  bool arm_singularity = false, push_saturated = false;
  double elbow_angle_min = 0;
  int cam_region = 0;  // 0 (no law), 1-3: region of eq. (20)-(21)
};

/// Answer to a start request.
enum class StartVerdict { kAccepted, kNotHolding, kInvalidEstimate, kNoStandUp };
const char* toString(StartVerdict v) noexcept;

class PhasePlanner {
 public:
  /// Throws std::invalid_argument if the configuration is out of range.
  explicit PhasePlanner(const PlannerConfig& config);
  /// One planning step (see the file comment). Real-time safe: no allocation, no exceptions. An input
  /// with a non-finite time, CoM or joint, or the wrong joint count, is not latched at t0 (the planner
  /// stays IDLE) and after t0 is ignored (the previous output is repeated); both are counted.
  void step(const PlannerInput& in, PlannerOutput& out) noexcept;

  /// An operator's start request (OP_START_STANDUP), acted on at the next step(). Accepted only in HOLD
  /// on a valid estimate with a stand-up configured; otherwise refused and counted (refusedStarts()).
  /// Real-time safe.
  StartVerdict requestStart() noexcept;

  Phase phase() const noexcept { return phase_; }
  bool started() const noexcept { return started_; }
  double startTime() const noexcept { return t0_; }
  const QuinticSegment& comSegment() const noexcept { return segment_; }
  std::uint64_t rejectedInputs() const noexcept { return rejected_; }
  std::uint64_t refusedStarts() const noexcept { return refused_starts_; }
  const PlannerConfig& config() const noexcept { return config_; }
  /// Phase times [s] (−1 while not reached) and causes.
  double commandTime() const noexcept { return command_time_; }
  double switchTime() const noexcept { return switch_time_; }
  double detachTime() const noexcept { return detach_time_; }
  double standingTime() const noexcept { return standing_time_; }
  SwitchCause switchCause() const noexcept { return switch_cause_; }
  DetachCause detachCause() const noexcept { return detach_cause_; }
  double riseHeightTarget() const noexcept { return z_final_; }  // z_f eq. (18) after clamping, 0 before

 private:
  void startPush(const PlannerInput& in) noexcept;
  void startRise(const PlannerInput& in) noexcept;
  void detachHands(const PlannerInput& in, DetachCause cause) noexcept;
  void pushReferences(const PlannerInput& in, PlannerOutput& out) noexcept;
  void riseReferences(const PlannerInput& in, double dt, PlannerOutput& out) noexcept;
  void waistReference(double t, PlannerOutput& out) const noexcept;
  void armReferences(double t, PlannerOutput& out) const noexcept;
  void switchDiagnostics(const PlannerInput& in, PlannerOutput& out) const noexcept;
  bool riseSettled(const PlannerInput& in) const noexcept;

  PlannerConfig config_;
  Phase phase_ = Phase::kIdle;
  bool start_requested_ = false, estimate_valid_ = false;
  std::uint64_t refused_starts_ = 0;
  double command_time_ = -1, switch_time_ = -1, detach_time_ = -1, standing_time_ = -1;
  SwitchCause switch_cause_ = SwitchCause::kNotReached;
  DetachCause detach_cause_ = DetachCause::kNotYet;
  double push_direction_ = 0, pendulum_length_ = 1, last_push_acc_ = 0, held_push_acc_ = 0;
  bool push_held_ = false;
  int saturation_count_ = 0;
  PendulumHeight last_pendulum_;
  double z_final_ = 0;
  QuinticBlend rise_[3];
  Quat waist_start_, waist_upright_;
  std::array<double, kNumJoints> arm_start_{};
  CamReferenceLaw cam_law_;
  double last_time_ = 0;
  std::array<bool, kNumContacts> contacts_{};
  bool started_ = false, aborted_ = false;
  double t0_ = 0;
  QuinticSegment segment_;
  Quat waist_ref_;
  std::size_t num_joints_ = 0;
  std::array<double, kNumJoints> q0_{};
  std::uint64_t rejected_ = 0;
  PlannerOutput last_{};
};

}  // namespace toro::planning
