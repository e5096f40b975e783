#pragma once
// dcm_planner: the stand-up phase machine (paper §III). Knows nothing of DDS.
//
// Computed now: the contact set of the scenario (stand: both soles; wall, chair, hardware-like: soles
// and both hands) and the phase, which stays IDLE.
// NOT computed yet: "stand" references holding the CoM at a target (issue 5); the push phase (11)-(13),
// (25), the 3D-DCM switch condition (16)-(17), the rising phase (18) and the CAM reference (20)-(21)
// (stand-up issue). Until then the references are zero and the CoM impedance mask is all off, which the
// wbc must read as "no CoM task".
#include <array>
#include <string>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::planning {

enum class Phase { Idle, Stand, Push, Rise, Abort };

struct PlannerInput {
  double time = 0;
  bool estimate_valid = false;
  Vec3 com, com_velocity, dcm, vrp;
};

struct PlannerOutput {
  Phase phase = Phase::Idle;
  std::array<bool, kNumContacts> active_contacts{};
  Vec3 com_position_ref, com_velocity_ref, com_acceleration_ref;
  std::array<bool, 3> com_impedance_mask{};
  Quat waist_orientation_ref;
  Vec3 waist_angular_velocity_ref, cam_ref, cam_rate_ref;
};

/// The contact set a scenario starts with. Throws std::invalid_argument naming an unknown scenario.
std::array<bool, kNumContacts> scenarioContacts(const std::string& scenario);

class PhasePlanner {
 public:
  explicit PhasePlanner(const std::string& scenario);
  /// One planning step. Real-time safe: no allocation, no exceptions.
  void step(const PlannerInput& in, PlannerOutput& out) noexcept;

 private:
  std::array<bool, kNumContacts> contacts_{};
};

}  // namespace toro::planning
