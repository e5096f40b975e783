#pragma once
// What a bridge back-end reads from its robot, simulated or real: plain data in robot joint order, no DDS.
// The sim plant fills it from the Bullet world, the CAN back-end from the CANopen master's feedback; the
// bridge core turns it into toro/robot_state and into the rows of bridge.csv.
#include <array>
#include <vector>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::bridge {

/// One tick of sensor data, sized once at start-up (the vectors have the back-end's joint count).
struct SensorReadout {
  std::vector<double> joint_position, joint_velocity, joint_torque;
  Quat imu_orientation;
  Vec3 imu_angular_velocity, imu_linear_acceleration;
  std::array<Wrench, kNumContacts> contact_wrench{};
  std::array<bool, kNumContacts> in_contact{};
};

/// Simulator-only truth, for evaluation and recording (published on toro/ground_truth, never used by
/// controllers).
struct GroundTruthReadout {
  Vec3 base_position;
  Quat base_orientation;
  Vec3 base_linear_velocity, base_angular_velocity;         // world
  Vec3 com_position, com_velocity;                          // world
  std::array<Wrench, kNumContacts> contact_wrench_world{};  // world axes, about the contact point
  std::array<bool, kNumContacts> in_contact{};
  Vec3 external_force;  // perturbation being applied (world) [N]
};

}  // namespace toro::bridge
