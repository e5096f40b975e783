// toro_posture scenarios: the contact targets and the nominal (human-like) posture an inverse-kinematics
// problem is posed with, read from YAML (common/posture/scenarios/*.yaml).
//
// Frame: the paper's inertial frame {I}: origin in the middle of the feet (between the two sole
// centres), z up, x toward the wall (Zambella et al., RA-L 2023, Sec. III and V). Units: m, rad.
// Not real-time: parsing allocates and throws.
#pragma once

#include <Eigen/Core>

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "toro/core/params.hpp"

namespace toro::posture {

// Thrown for bad scenario input. what() names the source (file path) and the offending key, with the
// YAML line where known, e.g. "scenarios/wall.yaml: com.position (line 9): expected a list of 3 numbers [m]".
using ScenarioError = core::ConfigError;

// A sole frame placed flat on the ground plane z = target.z (its z axis vertical), heading `yaw`.
struct FootTarget {
  std::string frame;         // URDF frame, e.g. "r_sole"
  Eigen::Vector3d position;  // {I} [m]
  double yaw = 0.0;          // heading about z [rad]; 0 = sole x axis along {I} x
};

// A point contact: only the frame origin's position is constrained.
struct PointTarget {
  std::string frame;         // URDF frame, e.g. "r_hand_contact"
  Eigen::Vector3d position;  // {I} [m]
};

struct SolverSettings {
  int max_iterations = 300;     // Gauss-Newton iterations, each O(nv^3)
  double tolerance = 1e-6;      // converged when every task residual is below this [m or rad]
  double limit_margin = 0.005;  // solutions stay this far inside every joint's position limits [rad]
  double damping = 1e-8;        // Levenberg-Marquardt damping of the task-space system [-]
};

struct Scenario {
  std::string name;
  std::string source;  // file path, or "<built-in stand>", used in error messages

  std::vector<FootTarget> feet;                    // hard tasks: 6-D pose each
  Eigen::Vector3d com = Eigen::Vector3d::Zero();   // CoM target {I} [m]
  std::array<bool, 3> com_axes{true, true, true};  // which CoM components are tasks (x, y, z)
  std::vector<PointTarget> hands;                  // hard tasks: 3-D position each (may be empty)

  // Posture regularisation, minimised in the null space of the tasks: Σ w_j (q_j - q_nom_j)^2 plus
  // w_base |log(R_nom^T R_base)|^2. Joints not listed have nominal 0 and weight 1.
  Eigen::Vector3d nominal_base_rpy = Eigen::Vector3d::Zero();  // pelvis roll, pitch, yaw [rad], R = Rz Ry Rx
  double base_orientation_weight = 1.0;                        // [-]
  std::vector<std::pair<std::string, double>> nominal_joints;  // joint name -> [rad]
  std::vector<std::pair<std::string, double>> joint_weights;   // joint name -> weight [-] (> 0)

  SolverSettings solver;

  /// What the file is, for messages; core::loadConfig / core::parseConfig (params.hpp) read one.
  static constexpr const char* kFileKind = "scenario file";
  /// The configuration of a parsed file, validated. Throws ConfigError naming the file, the key and the
  /// line. Start-up only.
  static Scenario fromParams(const core::Param& root);
};

// The project's nominal standing posture problem: soles flat at y = ±0.11295 m, CoM above the middle
// of the feet (x, y only; its height follows from the posture), knees slightly bent, arms hanging.
// scenarios/stand.yaml holds the same problem.
Scenario standingScenario();

// Feet targets of the paper's scenarios: sole centres at (0, ±0.11295, 0), flat, heading +x.
inline constexpr double kHalfFeetDistance = 0.11295;  // [m] (sheet §3.2)

}  // namespace toro::posture
