// toro_wbc configuration: gains and limits of the passivity-based whole-body controller, one YAML file
// per scenario (services/wbc/config/<scenario>.yaml). Schema, units and defaults: see
// services/wbc/config/stand.yaml (every key is required unless marked optional there).
// Not real-time: parsing allocates and throws.
#pragma once

#include <Eigen/Core>

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "toro/core/params.hpp"

namespace toro::wbc {

/// Bad configuration. what() names the source (file path or "<string>") and the dotted key, with the
/// YAML line where known, e.g. "config/wall.yaml: contacts.r_hand.max_normal_force (line 40): must be > 0 [N]
/// (got -5)".
using WbcConfigError = core::ConfigError;

/// How the feedforward CoM wrench w_c^ff of eq. (6) and the joint feedforward τ_ff of eq. (7) are formed.
enum class FeedforwardMode {
  kFull,    ///< eq. (6)/eq. (7): M_c ν̇^cmd + C_c ν^cmd with the model's CoM-coordinate M_c, C_c.
  kLinear,  ///< w_ff = (m ẍ_c^cmd, 0), τ_ff = 0 (simplified; no Coriolis, no angular feedforward).
};

/// Surface contact of a sole (frames r_sole / l_sole: centre of the sole's bottom face, z normal).
struct FootContactConfig {
  double friction = 0.7;             ///< μ [-], Coulomb; the QP uses the inscribed pyramid μ/√2
  double min_normal_force = 10.0;    ///< f_min [N] ≥ 0, unilateral bound f_z ≥ f_min when fully active
  double max_normal_force = 2000.0;  ///< [N] > f_min
  double sole_length = 0.19;         ///< [m] along the sole x axis (frame centred)
  double sole_width = 0.10;          ///< [m] along the sole y axis
  double cop_margin = 0.01;          ///< [m] the CoP stays this far inside every sole edge
  double yaw_torque_coefficient = 0.02;  ///< γ [m]: |τ_z| ≤ γ f_z in the sole frame
};

/// Point contact of a hand (frames r_hand_contact / l_hand_contact: centre of the contact sphere).
struct HandContactConfig {
  double friction = 0.5;             ///< μ [-]; the QP uses the inscribed pyramid μ/√2
  double min_normal_force = 0.0;     ///< [N] ≥ 0
  double max_normal_force = 1000.0;  ///< f_⊥ max [N] (paper §IV-A: 1000 sim, 50 hardware)
  /// Unit contact normal in world (normalised on load): the direction in which the environment pushes
  /// the hand. Wall in front of the robot (x toward the wall): (-1, 0, 0); armrest below: (0, 0, 1).
  Eigen::Vector3d normal{-1.0, 0.0, 0.0};
};

struct WbcConfig {
  std::string source;  ///< file path or "<string>": for messages

  double control_period = 0.001;        ///< [s] > 0: time step of the contact ramps
  double torque_limit_fraction = 0.75;  ///< eq. (22): τ̄ = fraction · URDF effort, in (0, 1]

  // CoM impedance eq. (5), world axes.
  Eigen::Vector3d com_stiffness{1000, 1000, 1000};  ///< K_c diag [N/m]
  Eigen::Vector3d com_damping{200, 200, 200};       ///< D_c diag [N s/m]
  // Waist (floating base) orientation impedance eq. (5), world axes.
  Eigen::Vector3d waist_stiffness{300, 300, 300};  ///< diag of the rotational stiffness [N m/rad]
  Eigen::Vector3d waist_damping{30, 30, 30};       ///< B_b diag [N m s/rad]

  FeedforwardMode feedforward = FeedforwardMode::kFull;

  // Wrench distribution QP eq. (6).
  Eigen::Matrix<double, 6, 1> wrench_weights;  ///< diag weights of ‖Ad^T w − w_des‖² (force [1/N²]; torque)
  double regularization = 1e-4;                ///< ε of ε‖w‖² [-]
  double even_split_weight = 0.0;              ///< weight of (f_n,r_sole − f_n,l_sole)² [-], optional
  /// weight of ((f_r_sole − f_l_sole)·d)² [-], d the horizontal unit vector from the right sole to the
  /// left: the soles' internal (squeeze or spread) force, which changes no CoM wrench; optional
  double squeeze_weight = 0.0;
  int max_iterations = 200;                    ///< active-set changes per QP solve
  int max_fallback_ticks = 10;                 ///< ticks on the last good solution before failure

  double contact_ramp_time = 0.1;  ///< [s] > 0: force bounds ramp 0 ↔ full over this time
  FootContactConfig feet;
  std::array<HandContactConfig, 2> hands;  ///< [right, left]

  // Joint impedance τ_f^imp = K_q (q − q^cmd) + D_q (q̇ − q̇^cmd) of the free joints.
  double joint_stiffness_default = 100.0;                                ///< [N m/rad]
  double joint_damping_default = 10.0;                                   ///< [N m s/rad]
  std::vector<std::pair<std::string, Eigen::Vector2d>> joint_overrides;  ///< name -> (K_q, D_q)

  double safe_damping_default = 5.0;  ///< [N m s/rad] damping gains sent with every JointCommand
  std::vector<std::pair<std::string, double>> safe_damping_overrides;  ///< name -> gain

  WbcConfig() { wrench_weights << 1.0, 1.0, 1.0, 10.0, 10.0, 10.0; }

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "the wbc configuration file";
  /// The configuration of a parsed file, validated. Throws ConfigError naming the file, the key and the
  /// line. Start-up only.
  static WbcConfig fromParams(const core::Param& root);
};

}  // namespace toro::wbc
