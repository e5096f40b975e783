#pragma once
// cam_optimizer: the whole-body motion optimizer of the CAM (paper §II-C (8)-(10), (19)). No DDS.
//
// Computed now: PASS-THROUGH. The commanded task-space motion equals the planner's references (CoM,
// waist, joint posture), joint velocity commands are zero, and the status says MOTION_PASSTHROUGH.
// NOT computed yet (CAM issue): A-bar = A J^-1 (8), the QPs for all-contacts and double support with
// warm start, the CAM constraint (9) and the posture tracking (10).
#include <array>
#include <cstddef>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::cam {

struct MotionReference {
  std::array<bool, kNumContacts> active_contacts{};
  Vec3 com_position, com_velocity, com_acceleration;
  std::array<bool, 3> com_impedance_mask{};
  Quat waist_orientation;
  Vec3 waist_angular_velocity, cam_ref;
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> joint_position{};
};

struct MotionCommand {
  MotionReference reference;                    // what the wbc should track
  std::array<double, kNumJoints> joint_velocity{};
  Vec3 cam_achieved;
  bool optimized = false;                       // false: pass-through
};

class MotionOptimizer {
 public:
  /// One step. Real-time safe: fixed-size data, no allocation, no exceptions.
  void step(const MotionReference& in, MotionCommand& out) noexcept;
};

}  // namespace toro::cam
