#pragma once
// dcm_planner: the stand-up phase machine (Zambella et al., RA-L 2023, §III). Knows nothing of DDS.
//
// Computed now: the "stand" behaviour. PHASE_IDLE (no CoM task: impedance mask all false, zero
// references) until the state estimate is valid; at the first valid tick t0 the planner latches the CoM
// x_0, the joint positions q_0 and the base (waist) orientation, and from then on publishes PHASE_STAND:
//   mode transition (scenario "stand"): CoM reference on a quintic from x_0 to the target x_f,
//     x_ref(t) = x_0 + (x_f - x_0) s(τ), τ = clamp((t - t0)/T, 0, 1), s = 10τ³ - 15τ⁴ + 6τ⁵,
//     ẋ_ref = (x_f - x_0) ṡ/T, ẍ_ref = (x_f - x_0) s̈/T² (zero velocity and acceleration at both ends),
//     x_f = (target x, target y, target height or the CoM height at t0);
//     with the waist orientation reference upright with the yaw ψ_0;
//   mode hold (wall, chair, hardware_like until their push/rise phases exist): x_ref = x_0, ẋ = ẍ = 0,
//     waist orientation reference = the base orientation at t0 (the whole posture is held).
// Both: impedance mask all true, zero waist angular velocity, CAM reference and its rate zero, joint
// posture reference q_0, the scenario's contact set.
// If the estimate becomes invalid after t0 the planner latches PHASE_ABORT (references frozen): an
// estimator that loses its state is not something to keep balancing on silently.
//
// NOT computed yet (stand-up issue): the push phase (11)-(13), (25), the 3D-DCM switch condition
// (16)-(17), the rising phase (18) and the CAM reference (20)-(21).
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::planning {

enum class Phase { Idle, Stand, Push, Rise, Abort };
const char* toString(Phase p) noexcept;

/// Thrown for bad configuration input; what() names the source (file) and the key (with the YAML line).
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

enum class StandMode { kTransition, kHold };

struct PlannerConfig {
  std::string source = "<defaults>";  // file path, for messages
  std::string scenario = "stand";
  std::array<bool, kNumContacts> contacts{true, true, false, false};  // kContactNames order
  StandMode stand_mode = StandMode::kTransition;
  double target_x = 0.0, target_y = 0.0;  // [m] CoM target in {I} (transition)
  double target_height = 0.0;             // [m] CoM target height; 0 = the CoM height at the first valid tick
  double transition_time = 1.0;           // [s] T of the quintic (transition), > 0
};

/// Reads and validates a planner configuration (services/dcm_planner/config/<scenario>.yaml documents
/// the keys). Throws ConfigError naming the file and the key.
PlannerConfig loadPlannerConfig(const std::string& path);
/// Same, from YAML text; `source_name` stands in for the path in error messages.
PlannerConfig parsePlannerConfig(const std::string& yaml_text, const std::string& source_name);

/// The scenario name of a --scenario value: the value itself, or the file stem of a path
/// ("sim_bridge/config/scenarios/wall.yaml" -> "wall").
std::string scenarioName(const std::string& scenario_option);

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
  Vec3 com, com_velocity, dcm, vrp;  // world {I}
  Quat base_orientation;             // pelvis (waist) in world
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{};  // [rad]
};

struct PlannerOutput {
  Phase phase = Phase::Idle;
  std::array<bool, kNumContacts> active_contacts{};
  Vec3 com_position_ref, com_velocity_ref, com_acceleration_ref;
  std::array<bool, 3> com_impedance_mask{};
  Quat waist_orientation_ref;
  Vec3 waist_angular_velocity_ref, cam_ref, cam_rate_ref;
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> joint_position_ref{};  // [rad]
};

class PhasePlanner {
 public:
  /// Throws std::invalid_argument if the configuration is out of range.
  explicit PhasePlanner(const PlannerConfig& config);
  /// One planning step (see the file comment). Real-time safe: no allocation, no exceptions. An input
  /// with a non-finite time, CoM or joint, or the wrong joint count, is not latched at t0 (the planner
  /// stays IDLE) and after t0 is ignored (the previous output is repeated); both are counted.
  void step(const PlannerInput& in, PlannerOutput& out) noexcept;

  bool started() const noexcept { return started_; }
  double startTime() const noexcept { return t0_; }
  const QuinticSegment& comSegment() const noexcept { return segment_; }
  std::uint64_t rejectedInputs() const noexcept { return rejected_; }
  const PlannerConfig& config() const noexcept { return config_; }

 private:
  PlannerConfig config_;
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
