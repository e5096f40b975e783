#pragma once
// State estimation of the floating base and the centroidal quantities (paper §II-D, §IV-A (23)-(24)).
// Knows nothing of DDS: the node converts samples to SensorFrame and EstimateFrame.
//
// Computed now: joint state pass-through, base orientation and world angular velocity from the pelvis
// IMU, contact states from the normal force of each contact sensor with hysteresis.
// NOT computed yet (issue 5, needs the model library): base position/velocity from leg kinematics fused
// with the IMU acceleration, CoM via the model, the CoM observer (23)-(24), DCM, VRP, CAM. Until then
// EstimateFrame::centroidal_valid stays false and those fields are zero.
#include <array>
#include <cstddef>

#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::estimation {

using toro::Quat;
using toro::Vec3;

struct SensorFrame {
  double time = 0;                                  // [s]
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{}, qd{}, tau{};  // [rad], [rad/s], [N m]
  Quat imu_orientation;                             // IMU (= pelvis) frame in world
  Vec3 imu_angular_velocity;                        // [rad/s], IMU frame
  Vec3 imu_linear_acceleration;                     // [m/s^2] specific force, IMU frame
  std::array<Vec3, kNumContacts> contact_force{};   // [N], contact frame (z = surface normal)
};

struct EstimateFrame {
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{}, qd{};
  Quat base_orientation;
  Vec3 base_angular_velocity;                       // world [rad/s]
  std::array<bool, kNumContacts> contact{};
  bool centroidal_valid = false;                    // false until base position, CoM, DCM... are estimated
  Vec3 base_position, base_linear_velocity, com, com_velocity, com_acceleration, dcm, vrp, cam;
};

/// Contact state from the measured normal force with hysteresis, so that a contact near the threshold
/// does not chatter: on above `on_force`, off below `off_force`.
struct ContactHysteresis {
  double on_force = 30.0;   // [N]
  double off_force = 10.0;  // [N]
};

class StateEstimator {
 public:
  struct Config {
    std::array<ContactHysteresis, kNumContacts> contacts{};
  };
  explicit StateEstimator(const Config& config);

  /// One estimation step. Real-time safe: fixed-size data, no allocation, no exceptions.
  void step(const SensorFrame& in, EstimateFrame& out) noexcept;

 private:
  Config config_;
  std::array<bool, kNumContacts> contact_{};
};

}  // namespace toro::estimation
