#pragma once
// cam_optimizer: the whole-body motion optimizer of the centroidal angular momentum (CAM) of
// Zambella et al., RA-L 2023, §II-C, eq. (8)-(10), with the push-phase use eq. (19) of §III-D and the two
// QP instances of §IV-A. No DDS.
//
// ================================ what one step computes ================================
// Ā = A J⁻¹ (eq. (8)) at the estimated configuration q, for the planner's active contacts
// (toro/cam_optimizer/task_map.hpp). ẋ is split into
//   ẋ_a  adjusted:  ω_b, the waist (= base, pelvis) angular velocity, world axes (always), and
//                   the 12 arm joint velocities r_shoulder_pitch..r_wrist_roll, l_shoulder_pitch..
//                   l_wrist_roll once both hands are out of the active set ("double support")
//   ẋ_u  unchanged, at their references ẋ_u^ref: the CoM velocity (com_velocity_ref), the contact
//                   velocities (0), the other free joints (joint_velocity_ref)
// and the QP
//   min  ½ Σ_i w_i (ẋ_a,i − ẋ_a,i^d)² + ½ w_rate ‖ẋ_a − ẋ_a^prev‖²
//   s.t. Ā_a ẋ_a = l_c^ref − Ā_u ẋ_u^ref                                   eq. (9) (eq. (19) for l_c^ref = 0)
//        −ω_max ≤ ω_b,i ≤ ω_max,   q̇_lo,j ≤ q̇_j ≤ q̇_hi,j
// with ẋ_a^d = ẋ_a^ref + K_p (x_a^ref − x_a^opt) of eq. (10): for the waist ω_b^ref + K_p,w·e_R with
// e_R the rotation vector of R_ref R_opt^T (world axes), for the arms q̇^ref + K_p,a (q^ref − q^opt).
// Arm bounds: ±arm_velocity_fraction · URDF velocity limit, tightened so that q^opt stays inside the
// URDF position limits for any step up to dt_max (q̇_hi = min(v, max(0, (q_max − q^opt)/dt_max)), and
// symmetrically q̇_lo; so 0 is always inside the box).
//
// Two qp::QpSolver instances of fixed size (§IV-A): "contacts" (3 variables, while a hand is in the
// active set) and "double support" (15 variables). With 3 variables the 3 equalities eq. (9) determine
// ω_b^opt (the paper's design: the cost only breaks ties it does not have); the rate term matters with
// 15. The double-support instance is initialised from the last solution of the first: ẋ_a^prev =
// (ω_b^opt of the last tick, joint_velocity_ref of the arms), its active bounds on ω_b seed the active
// set, and the integrated states continue (R_opt keeps integrating; the arm positions start from their
// references, which the command equalled until then).
//
// x_a^opt is the integrated command: R_opt(k) = exp(dt [ω_b^opt(k−1)]×) R_opt(k−1), q_arm^opt(k) =
// q_arm^opt(k−1) + dt q̇_arm^opt(k−1) (double support only, clamped to the URDF limits), dt = header
// time difference clamped to [dt_min, dt_max]. They (re)start at the references (R_opt = R_ref,
// q_arm^opt = joint_position_ref) on the first optimised tick after a pass-through, a fallback or a
// failure, and the arm positions at the hand-over.
//
// ======================= eq. (9) weighted in double support (our deviation) =======================
// With cam_weight_double_support = w_l > 0 the double-support instance has no equality: eq. (9) becomes
// the cost term ½ w_l ‖Ā_a ẋ_a − b‖² (b = l_c^ref − Ā_u ẋ_u^ref), i.e. H = W + w_rate I + w_l Ā_aᵀĀ_a,
// refactorised every tick. Why (measured in the wall stand-up, test/campaigns/standup_start_sweep.sh): as
// an equality with l_c^ref ≈ 0 the waist can turn only by swinging the arms the other way (CAM per rad/s
// at the rise postures: pelvis pitch ~5.4, a shoulder pitch ~0.8 kg m²/s), so the pelvis stayed pitched
// ~50° through the rise, the hip pitch joints sat on their eq. (22) limit for ~0.6 s and the soles slid
// ~7 mm; weighted (w_l = 0.3) the waist follows eq. (10) to upright by the end of the rise, the CAM it
// costs (up to ~12 kg m²/s) is absorbed by the wbc's contact wrenches, and the soles slide ~3 mm. The
// contacts instance (hands held, push phase) keeps eq. (9) an equality (eq. (19)), as in the paper.
// The bound of the next section then reads (no equality; H ⪰ h_min I, the same h_min):
//   ‖ẋ_a^opt − ẋ_a^prev‖ ≤ B_w = ‖W e + w_l Ā_aᵀ r‖ / h_min      (z = H⁻¹ (W e + w_l Ā_aᵀ r))
//
// ============================ the rate term bounds the jump ============================
// Let p = ẋ_a^prev, e = ẋ_a^d − p, r = b − Ā_a p (b the right-hand side of eq. (9): the CAM the previous
// adjusted velocities miss under the current Ā), W = diag(w_i), H = W + w_rate I, h_min/h_max the
// smallest/largest diagonal entry of H and σ the smallest singular value of Ā_a. If no box bound is
// active at the solution, z = ẋ_a^opt − p solves min ½ zᵀHz − zᵀWe s.t. Ā_a z = r, so
//   z = P u + s,  u = H⁻¹We,  s = H⁻¹Ā_aᵀ(Ā_a H⁻¹ Ā_aᵀ)⁻¹ r,  P the H-orthogonal projector on null(Ā_a),
// and Pu ⟂_H s, hence ‖z‖²_H = ‖Pu‖²_H + ‖s‖²_H ≤ uᵀHu + rᵀ(Ā_a H⁻¹ Ā_aᵀ)⁻¹r, with
// uᵀHu = Σ_i w_i² e_i²/(w_i + w_rate) and Ā_a H⁻¹ Ā_aᵀ ⪰ σ² I / h_max. With ‖z‖² ≤ ‖z‖²_H / h_min:
//
//   ‖ẋ_a^opt − ẋ_a^prev‖ ≤ B = sqrt( Σ_i w_i² e_i² / ((w_i + w_rate) h_min) + ‖r‖² h_max / (h_min σ²) )
//
// and in particular ‖Δω_b^opt‖ ≤ B at the hand-over. The first term is the posture-tracking pull of
// eq. (10), shrunk by w_i/(w_i + w_rate) (→ 0 as w_rate grows); the second is what eq. (9) itself requires
// (→ ‖r‖/σ, the minimum change that meets the new constraint, as w_rate grows). MotionOutput reports
// B (rate_change_bound, +inf when a box bound is active: the derivation then needs the active bounds
// as extra equalities) and ‖z‖ (rate_change) on every optimised tick.
// At a hand-over while the CoM moves, r is dominated by the CAM of the arm motion that J⁺ implied
// while the hands were held and that stops at the release (the arms go to joint_velocity_ref): no
// w_rate removes that part (wall-lean test posture, ẋ_c = (0.3, 0, 0.1) m/s: |Δω_b| = 0.33 rad/s with
// or without the rate term, B = 1.06; at rest the pull term alone: 0.003 rad/s with w_rate = 10 against
// 0.034 without).
//
// ================================= statuses =================================
// kPassThrough  phase IDLE/HOLD/ABORT or enabled = false: the references pass through (joint velocity
//               command = joint_velocity_ref); the integrated state is reset to the references.
//               Phase STANDING (the rise is over): the last optimised waist/arm command is handed back
//               to the references along a quintic time scaling in standing_hand_back_time (note
//               kStandingHandBack), then the references pass through. Why: with eq. (9) a hard equality and
//               l_c^ref = 0 the waist can only turn by swinging the arms (CAM per rad/s at the standing
//               posture: pelvis pitch 5.4, shoulder pitch 0.8, elbow 0.47 kg m^2/s), so the pelvis would
//               stay pitched where the push left it (~30 deg in the wall stand-up). With eq. (9) weighted in
//               double support (wall.yaml) the waist is already upright then and the hand-back is small.
// kOptimal      phases PUSH/RISE: the QP solution (see MotionOutput).
// kFallback     an optimised phase, but the QP did not return Optimal (e.g. the bounds make eq. (9)
//               infeasible; never for eq. (9) weighted, whose instance has bounds only: an l_c^ref out of
//               reach drives the adjusted velocities to their bounds instead), the estimate is
//               invalid/non-finite, the base quaternion is not unit, the time or cam_ref is non-finite, or Ā
//               could not be computed: the references pass through (waist_orientation = ref, ω = ref, joints
//               = refs); the integrated state is reset.
// kFailed       the references themselves are unusable (non-finite entries, a non-unit waist
//               quaternion, not exactly 27 joints): every bad entry is replaced by the last command's
//               value (positions, orientation) or 0 (velocities, acceleration, CAM); the good entries
//               pass through. Any phase. The command is never NaN.
// fallback_consecutive / fallback_total count the kFallback ticks and the kFailed ticks of the
// optimised phases; failed_total counts every kFailed tick (e.g. the planner's IDLE ticks without
// joint references).
//
// Real-time: the constructor allocates and may throw (std::invalid_argument); step() and reset() do
// not allocate, do not throw, take no lock and run bounded loops (the QP is bounded by
// qp_max_iterations).
#include <toro/core/robot_layout.hpp>
#include <toro/model/model.hpp>
#include <toro/qp/qp_solver.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "toro/cam_optimizer/config.hpp"
#include "toro/cam_optimizer/task_map.hpp"

namespace toro::cam {

/// Same order as msg::StandUpPhase.
enum class Phase : std::uint8_t { kIdle, kHold, kPush, kRise, kStanding, kAbort };
/// Same order as msg::MotionStatus.
enum class MotionStatus : std::uint8_t { kPassThrough, kOptimal, kFallback, kFailed };
/// Why a tick was not kOptimal.
enum class MotionNote : std::uint8_t {
  kNone,              ///< kOptimal
  kDisabled,          ///< enabled = false
  kPhase,             ///< phase IDLE/HOLD/ABORT
  kInvalidReference,  ///< kFailed: see the status comment
  kInvalidEstimate,   ///< estimate_valid false, wrong joint count, non-finite or non-unit base quaternion
  kInvalidCamReference,
  kInvalidTime,
  kTaskMapFailed,     ///< Ā not computable (non-finite, factorisation failed)
  kQpFailed,          ///< QP status not Optimal (MotionOutput::qp_status says which)
  kStandingHandBack,  ///< STANDING: the optimised command handed back to the references (pass-through)
};
const char* toString(MotionStatus s) noexcept;
const char* toString(MotionNote n) noexcept;

using JointVector = Eigen::Matrix<double, static_cast<int>(kNumJoints), 1>;
inline constexpr int kNumArmJoints = 12;
inline constexpr int kMaxVariables = 3 + kNumArmJoints;
/// The adjusted arm joints, in ẋ_a order after ω_b.
inline constexpr std::array<const char*, kNumArmJoints> kArmJointNames = {
    "r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist_yaw", "r_wrist_roll",
    "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow", "l_wrist_yaw", "l_wrist_roll"};
using VariableVector = Eigen::Matrix<double, kMaxVariables, 1>;

/// One tick: PlannerCommand(k) and EstimatedState(k). Joint vectors in kJointNames order.
struct MotionInput {
  double time = 0.0;  ///< header time of the tick [s]
  Phase phase = Phase::kIdle;
  std::array<bool, kNumContacts> active_contacts{};  ///< planner's active set, contact order
  Eigen::Vector3d com_position_ref = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_velocity_ref = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_acceleration_ref = Eigen::Vector3d::Zero();
  std::array<bool, 3> com_impedance_mask{};
  Eigen::Quaterniond waist_orientation_ref = Eigen::Quaterniond::Identity();
  Eigen::Vector3d waist_angular_velocity_ref = Eigen::Vector3d::Zero();  ///< world axes
  Eigen::Vector3d cam_ref = Eigen::Vector3d::Zero();                     ///< l_c^ref [kg m²/s]
  std::size_t num_joint_refs = kNumJoints;  ///< entries the planner sent (must be kNumJoints)
  JointVector joint_position_ref = JointVector::Zero();
  JointVector joint_velocity_ref = JointVector::Zero();

  bool estimate_valid = false;  ///< an EstimatedState with valid = true is there
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond base_orientation = Eigen::Quaterniond::Identity();
  std::size_t num_joint_estimates = kNumJoints;
  JointVector joint_position = JointVector::Zero();  ///< estimated
};

/// The MotionCommand of the tick plus diagnostics.
struct MotionOutput {
  // ---- the command ----
  MotionStatus status = MotionStatus::kPassThrough;
  std::array<bool, kNumContacts> active_contacts{};        ///< = input
  Eigen::Vector3d com_position = Eigen::Vector3d::Zero();  ///< = refs (pass through)
  Eigen::Vector3d com_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_acceleration = Eigen::Vector3d::Zero();
  std::array<bool, 3> com_impedance_mask{};
  Eigen::Quaterniond waist_orientation = Eigen::Quaterniond::Identity();  ///< R_b^opt (kOptimal)
  Eigen::Vector3d waist_angular_velocity = Eigen::Vector3d::Zero();       ///< ω_b^opt (kOptimal), world
  JointVector joint_position = JointVector::Zero();   ///< refs; arms integrated in double support
  JointVector joint_velocity = JointVector::Zero();   ///< joint_velocity_ref; arms q̇^opt in double support
  Eigen::Vector3d cam_ref = Eigen::Vector3d::Zero();  ///< = input (0 if non-finite)
  /// Ā_a ẋ_a^opt + Ā_u ẋ_u^ref, the CAM the command implies eq. (9) (kOptimal); on a QP fallback the CAM
  /// the references imply; 0 when Ā was not computed.
  Eigen::Vector3d cam_achieved = Eigen::Vector3d::Zero();

  // ---- diagnostics ----
  MotionNote note = MotionNote::kNone;
  int qp_variables = 0;  ///< 3 (contacts), 15 (double support), 0 when no QP ran
  qp::QpStatus qp_status = qp::QpStatus::kOptimal;
  int qp_iterations = 0;
  bool double_support = false;  ///< both hands out of the active set
  double dt = 0.0;              ///< integration step used this tick (0 on a (re)start)
  double cam_residual = 0.0;    ///< ‖cam_achieved − cam_ref‖ (kOptimal)
  double rate_change = 0.0;     ///< ‖ẋ_a^opt − ẋ_a^prev‖ (kOptimal)
  /// The bound B of the file comment on rate_change; +inf when a box bound is active.
  double rate_change_bound = std::numeric_limits<double>::infinity();
  VariableVector xa_opt = VariableVector::Zero();      ///< first qp_variables entries used
  VariableVector xa_desired = VariableVector::Zero();  ///< ẋ_a^d of eq. (10)
  VariableVector xa_prev = VariableVector::Zero();     ///< ẋ_a^prev of the rate term
  std::uint64_t fallback_consecutive = 0;
  std::uint64_t fallback_total = 0;
  std::uint64_t failed_total = 0;
};

class MotionOptimizer {
 public:
  /// model: floating base, the joints of kJointNames in that order, the contact frames of
  /// task_map.hpp (kept by reference: must outlive the optimizer). Throws std::invalid_argument.
  MotionOptimizer(const model::Model& model, OptimizerConfig config);

  /// One tick. Real-time safe (see the file comment): no allocation, no exception, bounded.
  void step(const MotionInput& in, MotionOutput& out) noexcept;
  /// Forgets the integrated state (the next optimised tick starts from the references) and the
  /// fallback counters. Real-time safe.
  void reset() noexcept;

  const OptimizerConfig& config() const noexcept { return config_; }
  /// Ā and J of the last optimised tick.
  const CentroidalTaskMap& taskMap() const noexcept { return map_; }

 private:
  bool validReferences(const MotionInput& in) const noexcept;
  void passReferences(const MotionInput& in, MotionOutput& out) const noexcept;
  void handBack(const MotionInput& in, MotionOutput& out) noexcept;
  void fail(const MotionInput& in, MotionOutput& out) noexcept;
  void fallBack(const MotionInput& in, MotionNote note, const Eigen::Vector3d& cam,
                MotionOutput& out) noexcept;
  void remember(MotionOutput& out) noexcept;  // keeps the command for kFailed, writes the counters

  // The pieces of step(), in its order. Each is real-time safe like step(): no allocation (the
  // problems, solvers and q_/xu_ are sized in the constructor), no exception, bounded loops; the
  // floating-point operations are step()'s, in its order (lockstep runs stay bit-identical).

  /// The QP instance of this tick (§IV-A): 3 variables (ω_b) while a hand is in the active set, 15
  /// (ω_b and the arm joints) in double support, and the row of ẋ of each adjusted variable.
  struct Instance {
    bool double_support = false;
    int variables = 3;
    std::array<int, kMaxVariables> row{};
  };
  /// Resets the per-tick diagnostics of `out` (and sets double_support). Real-time safe.
  void clearDiagnostics(const MotionInput& in, MotionOutput& out) const noexcept;
  /// Answers the ticks that are not optimised: bad references (kFailed), the STANDING hand-back, a
  /// pass-through phase, an unusable estimate, time or cam_ref (kFallback). True when `out` is written.
  /// Real-time safe.
  bool answeredWithoutQp(const MotionInput& in, MotionOutput& out) noexcept;
  /// Ā at the estimated configuration, eq. (8), and the adjusted rows of `inst` (double_support set by
  /// the caller). False when Ā cannot be computed. Real-time safe.
  bool computeTaskMap(const MotionInput& in, Instance& inst) noexcept;
  /// Advances (or restarts at the references) the integrated state x_a^opt; writes out.dt.
  /// Real-time safe.
  void integrateState(const MotionInput& in, const Instance& inst, const Eigen::Quaterniond& R_ref,
                      MotionOutput& out) noexcept;
  /// Ā_u ẋ_u^ref, the CAM of the unchanged velocities at their references (fills xu_). Real-time safe.
  Eigen::Vector3d unchangedCam(const MotionInput& in, const Instance& inst) noexcept;
  /// The QP of eq. (9), eq. (10) into `p`; ẋ_a^ref into `xref`, ẋ_a^d and ẋ_a^prev into out.xa_desired and
  /// out.xa_prev. Real-time safe.
  void fillQp(const MotionInput& in, const Instance& inst, const Eigen::Quaterniond& R_ref,
              const Eigen::Vector3d& cam_u, qp::QpProblem& p, VariableVector& xref,
              MotionOutput& out) noexcept;
  /// Solves `p` with `s`: warm from its own last solution, seeded from the other instance's active
  /// ω_b bounds at an instance switch, cold after a reset. Real-time safe.
  qp::QpStatus solveQp(const Instance& inst, const qp::QpProblem& p, qp::QpSolver& s) noexcept;
  /// The command of an optimal solution of `s`, the CAM it achieves and ‖ẋ_a^opt − ẋ_a^prev‖.
  /// Real-time safe.
  void writeCommand(const MotionInput& in, const Instance& inst, const Eigen::Vector3d& cam_u,
                    const qp::QpSolver& s, MotionOutput& out) const noexcept;
  /// out.rate_change_bound: the bound B of the file comment, left +inf while a box bound is active.
  /// Real-time safe.
  void boundRateChange(const Instance& inst, const qp::QpProblem& p, const qp::QpSolver& s,
                       MotionOutput& out) const noexcept;
  /// Keeps the solution as ẋ_a^prev of the next tick and marks the tick kOptimal. Real-time safe.
  void keepSolution(const MotionInput& in, const Instance& inst, const qp::QpSolver& s,
                    MotionOutput& out) noexcept;

  OptimizerConfig config_;
  CentroidalTaskMap map_;
  std::array<int, kNumArmJoints> arm_joint_{};  // model joint index of each adjusted arm joint
  std::array<double, kNumArmJoints> arm_vmax_{}, arm_qmin_{}, arm_qmax_{};

  qp::QpSolver solver_contacts_, solver_double_;
  qp::QpProblem problem_contacts_, problem_double_;
  std::array<qp::ActiveConstraint, kMaxVariables> warm_{};
  // eq. (9) of the tick: Ā_a (first `variables` columns) and l_c^ref − Ā_u ẋ_u^ref.
  Eigen::Matrix<double, 3, kMaxVariables> cam_map_ = Eigen::Matrix<double, 3, kMaxVariables>::Zero();
  Eigen::Vector3d cam_target_ = Eigen::Vector3d::Zero();
  int last_instance_ = 0;  // variables of the instance solved last (0: none since reset)

  Eigen::VectorXd q_;   // nq
  Eigen::VectorXd xu_;  // nv: ẋ_u^ref in ẋ rows (adjusted rows 0)

  // Integrated state x_a^opt and the previous adjusted velocities.
  bool have_state_ = false;
  bool prev_double_ = false;
  double t_prev_ = 0.0;
  Eigen::Quaterniond R_opt_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_prev_ = Eigen::Vector3d::Zero();
  std::array<double, kNumArmJoints> q_arm_{}, qd_arm_prev_{};

  // STANDING hand-back: the command at its start and when it started.
  bool handing_back_ = false;
  double hand_back_t0_ = 0.0;
  Eigen::Quaterniond R_hand_back_ = Eigen::Quaterniond::Identity();
  std::array<double, kNumArmJoints> q_hand_back_{};

  // Last command (held entries of a kFailed tick).
  Eigen::Vector3d last_com_position_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_waist_ = Eigen::Quaterniond::Identity();
  JointVector last_joint_position_ = JointVector::Zero();

  std::uint64_t fallback_consecutive_ = 0, fallback_total_ = 0, failed_total_ = 0;
};

}  // namespace toro::cam
