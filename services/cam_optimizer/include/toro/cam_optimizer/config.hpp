#pragma once
// Configuration of the whole-body motion optimizer of the CAM (paper §II-C, eq. (8)-(10), eq. (19)).
// One YAML file, services/cam_optimizer/config/optimizer.yaml; every key is required, unknown keys
// are errors, and every error names the file, the key and the YAML line.
#include <stdexcept>
#include <string>

#include "toro/core/params.hpp"

namespace toro::cam {

/// Bad configuration. Derives from std::invalid_argument, so a node turns it into exit code 2.
using ConfigError = core::ConfigError;

struct OptimizerConfig {
  std::string source = "<defaults>";  ///< file the values came from (error messages)

  /// false: every tick is a pass-through of the planner's references (MOTION_PASSTHROUGH).
  bool enabled = true;

  // ---- eq. (10): ẋ_a^d = ẋ_a^ref + K_p (x_a^ref − x_a^opt) ----
  double kp_waist = 5.0;  ///< [1/s] on the waist orientation error (rotation vector, world axes)
  double kp_arms = 5.0;   ///< [1/s] on the arm joint position errors (double support only)
  /// [s] STANDING: the optimised waist/arm command is handed back to the planner's references in this time.
  double standing_hand_back_time = 0.8;

  // ---- QP cost ½ Σ w_i (ẋ_a,i − ẋ_a,i^d)² + ½ w_rate ‖ẋ_a − ẋ_a^prev‖² ----
  double weight_waist = 1.0;  ///< w_i of the three waist angular velocity components
  double weight_arms = 1.0;   ///< w_i of the twelve arm joint velocities
  double weight_rate = 10.0;  ///< w_rate (>= 0); bounds the jump at the hand-over, see optimizer.hpp

  /// w_l of eq. (9) in the double-support (rise) instance: 0 = eq. (9) a hard equality (the paper);
  /// > 0 = eq. (9) a cost term ½ w_l ‖Ā_a ẋ_a − (l_c^ref − Ā_u ẋ_u^ref)‖² [(kg m²/s)⁻²], so that the
  /// waist may follow eq. (10) at the price of CAM the wbc then absorbs. See config/optimizer.yaml.
  double cam_weight_double_support = 0.0;

  // ---- box bounds on ẋ_a ----
  double waist_angular_velocity_limit = 2.0;  ///< [rad/s] |ω_b,i| per world axis
  double arm_velocity_fraction = 0.5;         ///< arm joint |q̇_j| ≤ this · URDF velocity limit

  // ---- time step of the integration of x_a^opt (header time difference) ----
  double dt_min = 1e-4;  ///< [s] smaller (or non-increasing) differences are clamped up to this
  double dt_max = 0.02;  ///< [s] larger differences are clamped down to this

  // ---- numerics ----
  double jacobian_regularization = 1e-12;  ///< ε of Āᵀ = (J Jᵀ + ε I)⁻¹ J Aᵀ (eq. (8), pseudo-inverse)
  int qp_max_iterations = 50;              ///< active-set changes per QP solve

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "the cam_optimizer configuration file";
  /// The configuration of a parsed file, validated. Throws ConfigError naming the file, the key and the
  /// line. Start-up only.
  static OptimizerConfig fromParams(const core::Param& root);
};

}  // namespace toro::cam
