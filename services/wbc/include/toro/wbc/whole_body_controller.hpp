// toro_wbc: passivity-based whole-body controller (Zambella et al., RA-L 2023, §II-B eq. (4)-(7) and §IV-A
// eq. (22); Henze, Roa, Ott, IJRR 2016). No DDS: the wbc node converts messages to WbcInput / WbcOutput.
//
// ===================================== CONVENTIONS AND DERIVATION =====================================
// State and model: toro::model conventions (q = [p_base, quat xyzw, joints], v = [world linear, world
// angular, q̇]). The paper's CoM coordinates (ν_c, q̇) = T v with ν_c = (ẋ_c, ω_b) (CoM velocity, base
// angular velocity, world axes) give the dynamics eq. (1) as (model::computeCentroidalCoordinates)
//     M_c (ν̇_c; q̈) + C_c (ν_c; q̇) + g_c = (0; τ) + Σ_i (J_i T⁻¹)ᵀ w_i,   g_c = (−w_g; 0) = (−m g₀; 0),
// where w_i is the wrench the ENVIRONMENT applies on the robot at contact i (world axes, about the
// contact point: sole frame origin / hand contact-sphere centre) and J_i the world-aligned frame
// Jacobian. J_i T⁻¹ = [Ad_i, J'_i] eq. (2): Ad_i = [[I, −[p_i − x_c]×], [0, I]] and Ad_iᵀ w_i is w_i moved
// to the CoM (force f_i, moment τ_i + (p_i − x_c) × f_i). Point contacts (hands) use the 3 linear rows.
//
// Subtracting the dynamics eq. (1) from the closed loop eq. (4) with the joints' torques eq. (7) gives, in
// the six upper rows, the wrench balance the distribution QP must satisfy:
//     Ad_cᵀ w = w_ff − w_g − w_imp,       w_ff = M_c,top ν̇^cmd + C_c,top ν^cmd          eq. (6)
// with w_imp = (K_c Δx_c + D_c Δẋ_c;  τ_r + B_b Δω_b)  the impedance wrench of eq. (5) (Δ = actual − cmd).
// The minus sign in front of w_imp is the physically required one (the contacts must push the CoM
// back toward x_c^cmd: x_c > x_c^cmd gives −K_c Δx_c), and follows from the −Jᵀ(w_imp; …) of eq. (4); the
// "+ w_imp" printed in eq. (6) only differs by taking w_imp as the restoring wrench. At rest with the CoM on
// its target, w_des = −w_g = (0, 0, m g, 0, 0, 0): the contacts carry the weight.
// The virtual rotational spring τ_r (Ott et al. 2011 quaternion spring): with the relative rotation
// (R_b^cmd)ᵀ R_b as the unit quaternion (η, ε) (η ≥ 0 by sign choice, shortest way), the error vector is
// e = R_b^cmd (2 η ε) (world axes; = θ·axis for small angles, and the axis is the same in both frames)
// and τ_r = K_rot e with a diagonal world-axis stiffness K_rot.
// Masked CoM axes (WbcInput::com_impedance_mask false) have zero impedance force (push phase: x).
// The lower rows give the joint torques
//     τ = τ_ff − J'ᵀ w − S_fᵀ τ_f^imp,   τ_ff = M_c,q ν̇^cmd + C_c,q ν^cmd                    eq. (7)
// (g_c has no joint rows in CoM coordinates: the joints' gravity load is carried through −J'ᵀ w), with
// τ_f^imp = K_q (q − q^cmd) + D_q (q̇ − q̇^cmd) on the free joints: every joint not on the chain of a
// contact in the QP (chain of a contact = the joints between the root and its frame that are not also
// on another contact's chain, so the waist is free: 6 joints per leg and per arm as in eq. (2)). A hand (3-D
// point contact) leaves three of its arm's motions free of any contact: on a hand chain the joint
// impedance is also applied projected into the null space of the hand's J' rows, P = I − J_hᵀ(J_h J_hᵀ +
// λI)⁻¹J_h (scaled by the ramp s), which no hand force balances, so it holds the wrist and the elbow's
// swivel without disturbing eq. (6) (not in the paper, which does not say how the arms' redundancy is held).
// Commanded motion: ν^cmd = (ẋ_c^cmd, ω_b^cmd, q̇^cmd), ν̇^cmd = (ẍ_c^cmd, 0, 0) (the command carries no
// angular or joint accelerations). FeedforwardMode::kLinear uses w_ff = (m ẍ_c^cmd, 0), τ_ff = 0.
//
// Wrench distribution QP eq. (6) over x = [w_r_sole (6), w_l_sole (6), f_r_hand (3), f_l_hand (3)] (18):
//   min ‖Ad_cᵀ x − w_des‖²_W + ε‖x‖² + ρ (f_n,r_sole − f_n,l_sole)²
//   feet (sole frame axes t_x, t_y, n):  s f_min ≤ n·f ≤ s f_max;  |t·f| ≤ (μ/√2) n·f (inscribed
//        pyramid); CoP inside the sole shrunk by the margin: |t_x·τ| ≤ (W/2 − m) n·f, |t_y·τ| ≤ (L/2 − m)
//        n·f; yaw torque |n·τ| ≤ γ n·f
//   hands (point contacts, configured world normal n): s f_min ≤ n·f ≤ s f_max (f_⊥ limit, §IV-A);
//        |t_k·f| ≤ (μ/√2) n·f for the two tangents t_k
//   torques eq. (22): −τ̄ − τ_ff + S_fᵀτ_f^imp ≤ −J'ᵀ x ≤ τ̄ − τ_ff + S_fᵀτ_f^imp,  τ̄ = fraction · URDF effort
//   contacts not in the QP: their variables are fixed to 0 (bounds), their rows are empty.
// s ∈ [0, 1] is the contact's ramp: it moves toward 1 (contact active) or 0 (inactive) by
// control_period / contact_ramp_time per step, so force bounds never jump. A contact is in the QP while
// it is active or s > 0. The joint impedance of a chain's joints is scaled by (1 − s), so an arm's
// joint impedance fades in as its hand is released. On the first step after construction/reset the
// ramps start at the commanded contact states (the initial contacts are established).
//
// QP failure: if the QP is not Optimal the last optimal contact wrenches are kept (torques recomputed
// with the current J', τ_ff, τ_imp and clamped to ±τ̄) for up to max_fallback_ticks consecutive steps;
// then (or at once when there is no previous solution) the step fails: WbcStepStatus::kFailed, zero
// torques. Failure latches until reset(); the node then commands joint damping.
// =======================================================================================================
#pragma once

#include <toro/model/model.hpp>
#include <toro/qp/qp_solver.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

#include "toro/wbc/config.hpp"

namespace toro::wbc {

/// Contact order everywhere (matches CONTACT_* in idl/Common.idl).
inline constexpr int kContactCount = 4;
inline constexpr int kRightSole = 0, kLeftSole = 1, kRightHand = 2, kLeftHand = 3;
/// Model frames of the contacts, in contact order.
inline constexpr std::array<const char*, kContactCount> kContactFrames = {"r_sole", "l_sole",
                                                                          "r_hand_contact", "l_hand_contact"};
/// Variables per contact in the QP: 6-D wrench for the soles, 3-D force for the hands.
inline constexpr std::array<int, kContactCount> kContactDims = {6, 6, 3, 3};
inline constexpr int kNumQpVariables = 18;

/// Inputs of one step. Construct once (sizes from the model); fill per tick without allocating.
struct WbcInput {
  explicit WbcInput(const model::Model& model);
  Eigen::VectorXd q;  ///< nq: estimated configuration (model conventions; quaternion renormalised)
  Eigen::VectorXd v;  ///< nv: estimated velocity (world base twist, joint rates)
  Eigen::Vector3d com_position_cmd = Eigen::Vector3d::Zero();      ///< x_c^cmd {I} [m]
  Eigen::Vector3d com_velocity_cmd = Eigen::Vector3d::Zero();      ///< ẋ_c^cmd [m/s]
  Eigen::Vector3d com_acceleration_cmd = Eigen::Vector3d::Zero();  ///< ẍ_c^cmd [m/s²]
  std::array<bool, 3> com_impedance_mask{true, true, true};        ///< false: no impedance force on that axis
  Eigen::Quaterniond waist_orientation_cmd = Eigen::Quaterniond::Identity();  ///< R_b^cmd (base/pelvis)
  Eigen::Vector3d waist_angular_velocity_cmd = Eigen::Vector3d::Zero();       ///< ω_b^cmd world [rad/s]
  Eigen::VectorXd joint_position_cmd;  ///< n: q^cmd [rad] (used on the free joints)
  Eigen::VectorXd joint_velocity_cmd;  ///< n: q̇^cmd [rad/s] (free joints' impedance and ν^cmd)
  std::array<bool, kContactCount> active_contacts{true, true, false, false};
};

enum class WbcStepStatus : std::uint8_t {
  kOk,            ///< QP optimal, torques from its solution
  kFallback,      ///< QP not optimal: last good contact wrenches reused (fallback_ticks ≤ max)
  kFailed,        ///< no usable solution (latched until reset()): zero torques, command damping
  kInvalidInput,  ///< NaN/Inf or a zero quaternion in the input: zero torques, nothing computed
};
const char* toString(WbcStepStatus status) noexcept;

/// Results of one step. Construct once; step() fills it in place.
struct WbcOutput {
  explicit WbcOutput(const model::Model& model);
  WbcStepStatus status = WbcStepStatus::kFailed;
  Eigen::VectorXd tau;  ///< n: joint torques eq. (7) [N m], within ±τ̄
  /// Contact wrenches (environment on robot), world axes about the contact point; hands (f, 0).
  std::array<model::Vector6d, kContactCount> contact_wrenches;
  std::array<bool, kContactCount> contact_in_qp{};               ///< active or still ramping down
  std::array<double, kContactCount> contact_ramp{};              ///< s ∈ [0, 1]
  model::Vector6d com_wrench_desired = model::Vector6d::Zero();  ///< eq. (6): w_ff − w_g − w_imp, at CoM
  model::Vector6d com_wrench_achieved = model::Vector6d::Zero();  ///< Ad_cᵀ w of the wrenches used
  model::Vector6d impedance_wrench = model::Vector6d::Zero();     ///< w_imp eq. (5)
  model::Vector6d feedforward_wrench = model::Vector6d::Zero();   ///< w_ff eq. (6)
  Eigen::VectorXd tau_feedforward;                                ///< n: τ_ff eq. (7)
  Eigen::VectorXd tau_impedance;  ///< n: S_fᵀ τ_f^imp (scaled by the free weights)
  qp::QpStatus qp_status = qp::QpStatus::kInvalidInput;
  bool qp_run = false;  ///< false when the step stopped before the QP (invalid input, latched failure)
  int qp_iterations = 0;
  double qp_solve_time_us = 0.0;               ///< CLOCK_MONOTONIC around the solve (diagnostics only)
  int fallback_ticks = 0;                      ///< consecutive steps on the last good solution
  std::vector<std::uint8_t> torque_saturated;  ///< n: 1 where |τ_j| reached τ̄_j (constraint eq. (22) active)
};

/// The controller. Holds the model by reference (it must outlive the controller) and preallocates
/// everything at construction.
class WholeBodyController {
 public:
  /// Throws WbcConfigError (naming config.source and the key) when a joint named in the config is not
  /// in the model, std::invalid_argument when the model is not floating-base or lacks a contact frame.
  WholeBodyController(const model::Model& model, WbcConfig config);

  /// One control step. Real-time promise: no heap allocation, no exception, no blocking call, bounded
  /// work (model algorithms O(n·depth), one QP solve of at most config.max_iterations active-set
  /// changes on 18 variables and 59 rows). Reads the monotonic clock only to report the solve time.
  WbcStepStatus step(const WbcInput& in, WbcOutput& out) noexcept;

  /// Clears the latched failure, the fallback state, the warm start and the ramps (next step takes the
  /// commanded contacts as established). Real-time safe.
  void reset() noexcept;

  const WbcConfig& config() const noexcept { return config_; }
  const model::Model& model() const noexcept { return model_; }
  /// Model data of the last step (poses, M_c, ...), for diagnostics and tests.
  const model::Data& data() const noexcept { return data_; }
  /// τ̄ (n) [N m]: torque_limit_fraction · URDF effort.
  const Eigen::VectorXd& torqueLimits() const noexcept { return tau_max_; }
  /// Joint impedance gains (n each) and the safe-mode damping gains (n) after config overrides.
  const Eigen::VectorXd& jointStiffness() const noexcept { return kq_; }
  const Eigen::VectorXd& jointDamping() const noexcept { return dq_; }
  const Eigen::VectorXd& safeDamping() const noexcept { return safe_damping_; }
  /// Bounds [lower, upper] on the normal force of contact c in the last QP [N] (0 when not in the QP).
  std::array<double, 2> normalForceBounds(int contact) const noexcept;
  /// The last QP problem (rows in the order of the file comment: per contact, then n torque rows).
  const qp::QpProblem& qpProblem() const noexcept { return problem_; }
  /// First C row of contact c's constraints, and of the torque rows.
  int contactRowBegin(int contact) const noexcept { return row_begin_[static_cast<std::size_t>(contact)]; }
  int torqueRowBegin() const noexcept { return torque_row_begin_; }
  /// Column of contact c's variables in the QP.
  int contactColumn(int contact) const noexcept { return col_[static_cast<std::size_t>(contact)]; }
  /// Joints on the chain of contact c (model joint indices), see the file comment.
  const std::vector<int>& chainJoints(int contact) const noexcept {
    return chain_[static_cast<std::size_t>(contact)];
  }

 private:
  bool validInput(const WbcInput& in) const noexcept;
  void updateRamps(const WbcInput& in) noexcept;
  void computeDesiredWrench(const WbcInput& in, WbcOutput& out) noexcept;
  void computeJointImpedance(const WbcInput& in, WbcOutput& out) noexcept;
  void buildQp(const WbcOutput& out) noexcept;
  void addHandChainNullspaceImpedance() noexcept;
  void finishTorques(const Eigen::Ref<const Eigen::VectorXd>& w, WbcOutput& out) noexcept;
  void fail(WbcOutput& out) noexcept;

  const model::Model& model_;
  WbcConfig config_;
  model::Data data_;
  int n_ = 0;

  std::array<int, kContactCount> frame_{};
  std::array<int, kContactCount> col_{};
  std::array<int, kContactCount> row_begin_{};
  std::array<int, kContactCount> rows_{};
  int torque_row_begin_ = 0;
  std::array<std::vector<int>, kContactCount> chain_;

  Eigen::VectorXd tau_max_, kq_, dq_, safe_damping_;
  Eigen::VectorXd free_weight_;  // n
  Eigen::VectorXd chain_impedance_;  // n: unweighted joint impedance t (for the hand chains' null space)
  static constexpr int kMaxChainJoints = 12;
  Eigen::VectorXd q_, nu_, nu_cmd_, nu_dot_cmd_, tau_ff_, tau_imp_, tau_raw_;
  Eigen::MatrixXd J6_, Jc_;  // 6 x nv
  Eigen::MatrixXd G_, WG_;   // 6 x 18: Ad_cᵀ, W Ad_cᵀ
  Eigen::MatrixXd JtT_;      // n x 18: J'ᵀ
  model::Vector6d w_des_ = model::Vector6d::Zero();
  Eigen::VectorXd w_used_, last_good_;  // 18

  std::array<double, kContactCount> ramp_{};
  std::array<bool, kContactCount> in_qp_{};
  std::array<std::array<double, 2>, kContactCount> fn_bounds_{};
  bool ramps_initialised_ = false;
  bool have_last_good_ = false;
  bool failed_ = false;
  bool cold_start_ = true;
  int fallback_ticks_ = 0;

  qp::QpProblem problem_;
  qp::QpSolver solver_;
};

}  // namespace toro::wbc
