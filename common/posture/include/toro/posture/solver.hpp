// toro_posture solver: whole-body inverse kinematics for multi-contact initial postures.
//
// Problem (configuration q of toro::model, floating base: q = [p_base, quat xyzw, joints]):
//   hard tasks   feet: sole frame pose (6-D), CoM position (selected axes), hands: point position (3-D)
//   bounds       lower + margin <= q_j <= upper - margin for every joint
//   objective    Σ w_j (q_j - q_nom_j)^2 + w_base |log(R_nom^T R_base)|^2  (human-like posture)
// Method: Gauss-Newton / SQP steps on the linearised tasks. Each step is the weighted minimum-norm
// correction toward the nominal posture that satisfies the linearised tasks,
//   Δ = d + W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λ I)⁻¹ (e - J d),   d = nominal - current,
// whose fixed point is the KKT point of the constrained posture objective. Joint bounds by clamping:
// a joint whose step would leave its range is put on its bound and removed from the free set
// (W⁻¹_jj = 0), and the step is recomputed (repeated until no free joint violates its range).
// Not real-time: allocates; intended for initial postures, tests and tools.
#pragma once

#include <toro/model/model.hpp>
#include <toro/posture/scenario.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace toro::posture {

struct TaskResidual {
  std::string name;      // e.g. "r_sole position", "com", "l_hand_contact position"
  double value = 0;      // Euclidean norm of the task error
  bool angular = false;  // true: [rad], false: [m]
};

/// How far a posture is from its own mirror image about the x-z plane of {I}: the pelvis's roll and yaw,
/// and the largest difference between a right joint and its left twin (toro.urdf mirrors the axes of its
/// twins: a mirrored posture has equal values on both sides).
struct MirrorAsymmetry {
  double value = 0;   // [rad] the largest of |roll|, |yaw| and the twins' differences
  std::string where;  // what it is: "pelvis roll", "pelvis yaw" or "r_knee / l_knee"
};

struct PostureSolution {
  Eigen::VectorXd q;       // nq, in {I}
  bool converged = false;  // every residual < scenario.solver.tolerance
  int iterations = 0;
  std::vector<TaskResidual> residuals;
  double max_position_residual = 0;               // [m]
  double max_orientation_residual = 0;            // [rad]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  // {I} [m]
  double min_limit_distance = 0;  // min over joints of the distance to the nearer position limit [rad]
  MirrorAsymmetry asymmetry;      // how far q is from the mirror image of itself (mirrorAsymmetry)
};

class PostureSolver {
 public:
  // model: floating base (throws ScenarioError otherwise). Keeps a reference: `model` must outlive
  // the solver.
  explicit PostureSolver(const model::Model& model);

  // Solves `scenario`. Throws ScenarioError naming scenario.source and the key when a frame or joint
  // name in the scenario is not in the model. Never throws for an unreachable target: the returned
  // solution then has converged = false and the residuals say how far it got.
  PostureSolution solve(const Scenario& scenario) const;

 private:
  const model::Model& model_;
};

/// The mirror asymmetry of q (nq; see MirrorAsymmetry). Joints named r_<x> are paired with l_<x>.
MirrorAsymmetry mirrorAsymmetry(const model::Model& model, const Eigen::VectorXd& q);

/// True when the problem is its own mirror image about the x-z plane: every r_ target (feet, hands) has an
/// l_ twin at the mirrored position (and heading), the CoM's y target is 0 or free, the nominal pelvis
/// has no roll or yaw and every r_ joint's nominal value and weight equal its l_ twin's. Its solution
/// should then be mirror-symmetric too; one that is not (MirrorAsymmetry of degrees) has broken the
/// symmetry on a joint limit: the posture the problem asks for is not reachable as such.
bool mirrorSymmetric(const Scenario& scenario);

// Position of the CoM above the mean height of the two sole frames [m] at configuration q (nq).
// Throws ScenarioError if the model has no r_sole / l_sole frames.
double comHeightAboveSoles(const model::Model& model, const Eigen::VectorXd& q);

// Roll, pitch, yaw [rad] of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll) (URDF convention).
Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R);

}  // namespace toro::posture
