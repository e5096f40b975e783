// toro_sim_world configuration: physics parameters, scenes and scenarios, read from YAML
// (sim_bridge/config/physics.yaml, sim_bridge/config/scenarios/*.yaml; schema in
// sim_bridge/config/README.md).
//
// Frame: the paper's inertial frame {I} (origin in the middle of the feet, z up, x toward the wall).
// Units: SI (m, s, N, rad). Not real-time: parsing allocates and throws.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "toro/core/params.hpp"

namespace toro::sim {

// Thrown for bad configuration. what() names the file and the offending key, with the YAML line where
// known, e.g. "physics.yaml: solver.iterations (line 7): must be >= 1 (got 0)".
using WorldConfigError = core::ConfigError;

struct JointFriction {
  double viscous = 0.0;  // [N m s/rad]  tau = -viscous * qd
  double coulomb = 0.0;  // [N m]        tau = -coulomb * tanh(qd / coulomb_velocity)
};

struct ImuNoise {
  double gyro_noise = 0.0;                               // white noise std dev per axis [rad/s]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();   // constant [rad/s], IMU axes
  double accel_noise = 0.0;                              // [m/s^2]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();  // [m/s^2], IMU axes
  double orientation_noise = 0.0;                        // small-angle rotation noise per axis [rad]
};

struct SensorNoise {
  std::uint64_t seed = 1;             // std::mt19937_64 seed (same seed -> same noise, bit for bit)
  double joint_position_noise = 0.0;  // [rad]
  double joint_velocity_noise = 0.0;  // [rad/s]
  double joint_torque_noise = 0.0;    // [N m]
  double wrench_force_noise = 0.0;    // [N]
  double wrench_torque_noise = 0.0;   // [N m]
  ImuNoise imu;
};

// The reference sensor noise level that sim_bridge's `--set sensor_noise=S` scales (physics.yaml ships
// with no noise): white noise std devs per 1 kHz sample of a torque-controlled humanoid's sensors,
// joint position 5e-5 rad (17-bit encoder: 4.8e-5 rad LSB), joint velocity 0.01 rad/s, joint torque
// 0.2 N m, F/T force 1 N and torque 0.05 N m, gyro 2e-3 rad/s, accelerometer 0.02 m/s^2, orientation
// 1e-3 rad; seed 1, no biases.
SensorNoise referenceSensorNoise();

struct PhysicsConfig {
  std::string source = "<default physics>";  // file path, used in messages
  double control_period = 0.001;             // [s] one Plant::step()
  int substeps = 2;                          // physics steps per control period (>= 1)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // [m/s^2] world

  // Sequential-impulse (PGS) solver of btMultiBodyConstraintSolver: at most solver_iterations per physics
  // step, fewer once an iteration's residual (Bullet's sum of squared row velocity errors, [m^2/s^2]) is
  // at most solver_residual_threshold (btContactSolverInfo::m_leastSquaresResidualThreshold; 0: only an
  // exactly converged iteration stops early).
  int solver_iterations = 50;
  double solver_residual_threshold = 0.0;
  double contact_erp = 0.2;             // Baumgarte factor of contact penetration per physics step [-]
  double contact_cfm = 0.0;             // constraint force mixing of contacts [-]
  double friction_erp = 0.2;            // [-]
  double joint_limit_erp = 0.2;         // btContactSolverInfo::m_erp used by the joint-limit rows [-]
  double linear_slop = 0.0;             // allowed penetration [m]
  double max_constraint_impulse = 1e4;  // btMultiBodyConstraint::setMaxAppliedImpulse of joint limits [N s]
  bool cone_friction = false;           // false: SOLVER_DISABLE_IMPLICIT_CONE_FRICTION (friction pyramid)
  bool articulated_warmstart = true;    // SOLVER_USE_ARTICULATED_WARMSTARTING
  double collision_margin = 0.001;      // margin of the box/cylinder collision shapes [m]

  double restitution = 0.0;              // [-] for every collider
  double contact_force_threshold = 1.0;  // [N] in_contact = normal force above this

  bool self_collision = true;
  // Collider pairs (URDF link names) that never collide, on top of the parent-child collider pairs
  // that are always excluded (nearest ancestor that carries a collider).
  std::vector<std::pair<std::string, std::string>> self_collision_exclude;

  JointFriction default_joint_friction;
  std::map<std::string, JointFriction> joint_friction;  // per joint name; overrides the default
  double coulomb_velocity = 0.01;                       // tanh smoothing velocity [rad/s]

  SensorNoise noise;

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "physics config file";
  /// The configuration of a parsed file, validated. Throws WorldConfigError naming the file, the key and
  /// the line. Start-up only.
  static PhysicsConfig fromParams(const core::Param& root);
};

struct GroundConfig {
  bool enabled = true;
  double friction = 0.9;  // [-] (combined with the robot's 1.0 by product, so this is the contact's mu)
};

struct WallConfig {
  bool enabled = false;
  bool at_hands = true;   // true: face at the solved hand-sphere surface (max x over the hands)
  double distance = 0.0;  // [m] face x from the feet' middle when !at_hands
  double friction = 0.8;
  Eigen::Vector3d size{0.2, 3.0, 2.5};  // [m] box (thickness x, width y, height z), bottom on z = 0
};

struct ChairConfig {
  bool enabled = false;
  // Seat: a box; its top at `seat_height`, or (seat_at_contact) raised from the floor until it touches
  // the robot (the pelvis/thighs) in the solved posture.
  bool seat_at_contact = true;
  double seat_height = 0.0;                    // [m] top of the seat when !seat_at_contact
  Eigen::Vector2d seat_center_xy{-0.4, 0.0};   // [m]
  Eigen::Vector3d seat_size{0.45, 0.5, 0.05};  // [m]
  // Armrests: one box per hand, centred under the hand sphere, top at its lowest point (at_hands) or
  // at `armrest_height`.
  bool armrests_at_hands = true;
  double armrest_height = 0.0;                    // [m]
  Eigen::Vector3d armrest_size{0.3, 0.08, 0.04};  // [m]
  double friction = 0.8;
};

struct SceneConfig {
  GroundConfig ground;
  WallConfig wall;
  ChairConfig chair;
  double spawn_gap = 0.0002;  // [m] lowest robot point above z = 0 at spawn (<= 0.001)
};

struct ScenarioConfig {
  std::string name;
  std::string source = "<scenario>";  // file path, used in messages
  std::string urdf_path;              // resolved (absolute or relative to the working directory)
  std::string posture_path;           // toro_posture scenario file (empty: built-in standing posture)
  SceneConfig scene;
};

// Readers. Relative paths inside a scenario file are resolved against the file's directory.
ScenarioConfig loadScenario(const std::string& path);
// `base_dir` resolves relative paths.
ScenarioConfig parseScenario(const std::string& yaml_text, const std::string& source_name,
                             const std::string& base_dir);

// The shipped config folder (sim_bridge/config in the source tree).
std::string defaultConfigDir();
std::string defaultPhysicsConfigPath();  // <config>/physics.yaml
// An existing file path is returned as is; a bare name ("wall", "chair", "stand", "hardware_like",
// "free_floating") maps to <config>/scenarios/<name>.yaml. Throws WorldConfigError listing the shipped
// names when neither exists.
std::string resolveScenarioPath(const std::string& name_or_file);

}  // namespace toro::sim
