#pragma once
// Configuration of the state estimator, read from YAML (services/state_estimator/config/estimator.yaml
// documents every key with its unit). Not real-time: parsing allocates and throws.
#include <array>
#include <stdexcept>
#include <string>

#include "toro/core/params.hpp"
#include "toro/core/robot_layout.hpp"

namespace toro::estimation {

/// Thrown for bad configuration input. what() names the source (file path) and the dotted key, with the
/// YAML line where known, e.g. "estimator.yaml: com_observer.kd (line 12): must be > 0; ...".
using ConfigError = core::ConfigError;

/// Contact state from the measured normal force with hysteresis, so that a contact near the threshold
/// does not chatter: on above `on_force`, off below `off_force`.
struct ContactHysteresis {
  double on_force = 30.0;   // [N]
  double off_force = 10.0;  // [N]
};

struct EstimatorConfig {
  std::string source = "<defaults>";  // where the values came from (file path), for messages

  double period = 0.001;        // [s] nominal tick, used when the sample times do not give a usable step
  double max_time_step = 0.02;  // [s] a time step above this (or <= 0) is replaced by `period`
  std::array<ContactHysteresis, kNumContacts> contacts{};  // kContactNames order

  // Base position/velocity: complementary filter of the IMU acceleration with the leg kinematics.
  double base_position_gain = 20.0;  // L_p [1/s]: correction of the position toward the kinematic one
  double base_velocity_gain = 30.0;  // L_v [1/s]: correction of the velocity toward the kinematic one
  bool use_imu_acceleration = true;  // false: predict with zero acceleration (kinematics only)
  double min_foot_weight = 1.0;      // [N] floor of a foot's normal-force weight while it is in contact
  bool align_yaw_to_feet = false;    // at initialisation, turn the world about z so the feet head +x
  double sole_half_length = 0.095;   // [m] half of the sole x extent (centre-of-pressure clamp)
  double sole_half_width = 0.05;     // [m] half of the sole y extent (centre-of-pressure clamp)

  // CoM observer eq. (23)-(24).
  double observer_kd = 25.0;  // K_d [1/s] eq. (23)
  double observer_kp = 10.0;  // K_p [1/s] eq. (24)
  /// Where eq. (23)'s acceleration comes from: the contact wrenches the wbc's QP computed (the paper's
  /// §IV-A; WbcStatus) or the ones the contacts' force sensors measured (RobotState).
  enum class ComAcceleration { kController, kContactSensors };
  ComAcceleration observer_acceleration = ComAcceleration::kController;

  // DCM/VRP time constant b = sqrt(dz/g) (§II-D). 0: dz = the CoM height above the soles at initialisation.
  double com_height = 0.0;  // [m]

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "the estimator configuration file";
  /// The configuration of a parsed file, validated. Throws ConfigError naming the file, the key and the
  /// line. Start-up only.
  static EstimatorConfig fromParams(const core::Param& root);
};

}  // namespace toro::estimation
