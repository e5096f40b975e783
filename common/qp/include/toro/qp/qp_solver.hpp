// toro_qp: dense strictly convex QP solver (Goldfarb-Idnani dual active-set method).
//
// Solves
//     min_x  ½ xᵀ H x + gᵀ x
//     s.t.   A_eq x  = b_eq                 (n_eq rows)
//            lower ≤ C x ≤ upper            (n_ineq two-sided rows, either side may be ±inf)
//            lb    ≤ x   ≤ ub               (simple bounds, either side may be ±inf)
// with H symmetric positive definite. This is the solver behind the wrench distribution QP eq. (6) with
// the torque constraints eq. (22) and the whole-body motion optimizer QP eq. (8)-(10), eq. (19).
//
// Algorithm: D. Goldfarb, A. Idnani, "A numerically stable dual method for solving strictly convex
// quadratic programs", Math. Programming 27 (1983) 1-33. The solver keeps J = L⁻ᵀQ and the upper
// triangular R of the QR factorisation L⁻¹N = Q[R; 0] (H = LLᵀ, N = normals of the active set) and
// updates both with Givens rotations when a constraint enters or leaves the active set. Starting from
// the unconstrained minimum, every iterate is the minimum over its active set with non-negative
// inequality multipliers (an "S-pair"); the most violated constraint is added each major iteration,
// dropping constraints whose multipliers would turn negative, until no constraint is violated
// (Optimal) or a violated constraint cannot be added (Infeasible: the dual is unbounded).
//
// Sign convention of the multipliers (all results): at the solution
//     H x + g = A_eqᵀ λ_eq + Cᵀ λ_ineq + λ_bound
// with λ_ineq[i] ≥ 0 when row i sits on its lower side, ≤ 0 on its upper side, 0 when inactive
// (likewise λ_bound); λ_eq and the multipliers of rows with lower == upper have either sign.
//
// Ill-conditioned active sets (nearly parallel active normals, multipliers ≫ 1): when a violated
// constraint cannot be added and the infeasibility certificate n⁺ = Σ rⱼnⱼ is no larger than its own
// rounding error (100·ε·Σ|rⱼ|(|bⱼ| + |nⱼᵀx|)), the constraint is accepted as satisfied for this
// solve rather than reporting a false Infeasible; maxViolation() reports the residual left.
//
// Simple bounds are handled as constraints with normal ±e_i, so their cost per iteration is O(n)
// instead of O(n²) for a general row. Rows (and bounds) with lower == upper exactly are equalities.
//
// Real-time use: size a QpSolver and a QpProblem once with resize(n, n_eq, n_ineq); after that
// solve() performs no heap allocation, throws no exception, takes no lock and runs a bounded number of
// iterations (QpSettings::max_iterations), each O((n_ineq + n)·n + n²) flops, plus an O(n³)
// Cholesky factorisation per solve, skipped (O(n²) check) when H and the regularisation are
// unchanged since the last solve of the instance. (Filling the QpProblem without allocating is the caller's
// job: assign into the sized members, e.g. p.C.block(...) = ..., p.H.noalias() = ...) An instance is not
// thread-safe; separate instances are independent.
//
// Results after a solve: Optimal → x() is the solution. Infeasible / IterationLimit → x(), the
// multipliers and activeSet() describe the last iterate (not a feasible point; the active set is a
// valid warm start for a retry). InvalidInput / NotPositiveDefinite → nothing was computed: x(), the
// multipliers and activeSet() keep the values of the previous solve.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace toro::qp {

enum class QpStatus : std::uint8_t {
  kOptimal,              ///< KKT conditions hold within the tolerances.
  kInfeasible,           ///< the constraints admit no point (inconsistent equalities, empty polytope, ...).
  kIterationLimit,       ///< QpSettings::max_iterations active-set changes without reaching optimality.
  kNotPositiveDefinite,  ///< H (+ regularisation) is not numerically positive definite.
  kInvalidInput,         ///< NaN/Inf in H, g, A_eq, b_eq, C; NaN bound; lower > upper; wrong dimensions.
};

/// Name of a status, e.g. "Optimal".
const char* toString(QpStatus status) noexcept;

/// Which block of the problem a constraint belongs to.
enum class ConstraintKind : std::uint8_t { kEquality, kInequality, kBound };
/// Which side of a two-sided constraint is active. Equal: lower == upper (an equality).
enum class ActiveSide : std::uint8_t { kLower, kUpper, kEqual };

/// One entry of an active set. index: row of A_eq (Equality), row of C (Inequality) or variable
/// (Bound).
struct ActiveConstraint {
  ConstraintKind kind = ConstraintKind::kInequality;
  int index = 0;
  ActiveSide side = ActiveSide::kLower;
  bool operator==(const ActiveConstraint&) const = default;
};

/// Problem data, owned so that it can be sized once and filled in place every tick.
/// Dimensions: n variables, n_eq equality rows, n_ineq inequality rows.
struct QpProblem {
  Eigen::MatrixXd H;      ///< n x n, symmetric positive definite; only the lower triangle is read.
  Eigen::VectorXd g;      ///< n
  Eigen::MatrixXd A_eq;   ///< n_eq x n
  Eigen::VectorXd b_eq;   ///< n_eq
  Eigen::MatrixXd C;      ///< n_ineq x n
  Eigen::VectorXd lower;  ///< n_ineq, may hold -inf
  Eigen::VectorXd upper;  ///< n_ineq, may hold +inf
  Eigen::VectorXd lb;     ///< n, may hold -inf
  Eigen::VectorXd ub;     ///< n, may hold +inf

  QpProblem() = default;
  QpProblem(int n, int n_eq, int n_ineq) { resize(n, n_eq, n_ineq); }
  /// Allocates and resets: H = I, everything else 0, all inequality sides and bounds infinite.
  void resize(int n, int n_eq, int n_ineq);
  int numVariables() const { return static_cast<int>(g.size()); }
  int numEqualities() const { return static_cast<int>(b_eq.size()); }
  int numInequalities() const { return static_cast<int>(lower.size()); }
};

struct QpSettings {
  /// Bound on active-set changes (constraint additions and drops, including the drops made while
  /// installing a warm start) per solve; reaching it returns IterationLimit.
  int max_iterations = 1000;
  /// A constraint counts as violated when its residual exceeds this times max(1, ‖row‖); the same
  /// test decides whether a linearly dependent equality is consistent.
  double feasibility_tolerance = 1e-9;
  /// A constraint normal n is linearly dependent on the active set when ‖J₂ᵀn‖ ≤ this · ‖Jᵀn‖,
  /// i.e. relative to its H⁻¹-norm, which makes the test invariant to the scaling of n.
  double dependence_tolerance = 1e-12;
  /// Cholesky pivot (before the square root) ≤ this · max_i H_ii (or ≤ 0) → NotPositiveDefinite.
  double pd_tolerance = 1e-13;
  /// Added to the diagonal of H before factorising (0 = off). With ρ > 0 the solver minimises
  /// ½xᵀ(H + ρI)x + gᵀx: use it only for H that are positive semidefinite by construction, and
  /// keep ρ small against H's scale (e.g. 1e-9·max H_ii) since it biases the solution.
  double regularization = 0.0;
};

/// Dense Goldfarb-Idnani solver with fixed dimensions per instance and preallocated storage for any
/// number of active constraints (at most n, since active normals stay linearly independent).
///
/// Warm start (solve_warm / solve with a warm set): after the equalities, the given inequality and
/// bound constraints are added in order to the factorisation, skipping entries out of range, with an
/// infinite active side, already present, or linearly dependent on those added before. x and the
/// multipliers are then set to the minimum subject to these constraints held as equalities; while an
/// inequality multiplier is negative, the most negative one is dropped (one iteration each) and the
/// point recomputed. The result is a valid starting S-pair of the dual method, which then runs as
/// from a cold start. When the previous active set is still optimal the solve costs one factorisation,
/// q Givens additions and one violation scan, with zero iterations.
class QpSolver {
 public:
  QpSolver() = default;
  QpSolver(int n, int n_eq, int n_ineq) { resize(n, n_eq, n_ineq); }

  /// Allocates all storage for problems of these dimensions (not real-time). Clears the active set.
  void resize(int n, int n_eq, int n_ineq);

  QpSettings& settings() { return settings_; }
  const QpSettings& settings() const { return settings_; }

  /// Cold start. Real-time safe once resized to the problem's dimensions (see file comment).
  QpStatus solve(const QpProblem& problem);
  /// Warm start from the final active set of the previous solve of this instance (cold start after
  /// resize). Real-time safe.
  QpStatus solveWarm(const QpProblem& problem);
  /// Warm start from an explicit active set (e.g. another instance's activeSet()); only Inequality
  /// and Bound entries are used, at most n of them. Real-time safe.
  QpStatus solve(const QpProblem& problem, std::span<const ActiveConstraint> warm_set);

  QpStatus status() const { return status_; }
  /// Active-set changes of the last solve (see QpSettings::max_iterations).
  int iterations() const { return iterations_; }
  /// Warm-start constraints accepted into the initial active set of the last solve.
  int warmStartAdded() const { return warm_added_; }
  /// Last iterate (the solution when Optimal), n.
  const Eigen::VectorXd& x() const { return x_; }
  /// ½ xᵀHx + gᵀx at x() (without the regularisation term).
  double objective() const { return objective_; }
  /// Largest constraint residual of x(), each divided by max(1, ‖row‖) (0 when x() is feasible).
  /// Optimal guarantees ≤ feasibility_tolerance except on ill-conditioned active sets, where a
  /// constraint violated by less than the rounding error of its infeasibility certificate is
  /// accepted (instead of a false Infeasible); this value then shows the residual left.
  double maxViolation() const { return max_violation_; }
  /// Multipliers, sign convention in the file comment: n_eq, n_ineq and n entries.
  const Eigen::VectorXd& eqMultipliers() const { return lambda_eq_; }
  const Eigen::VectorXd& ineqMultipliers() const { return lambda_ineq_; }
  const Eigen::VectorXd& boundMultipliers() const { return lambda_bound_; }
  /// Final active set without the A_eq rows (always active), in the order the constraints entered.
  std::span<const ActiveConstraint> activeSet() const {
    return {active_out_.data(), static_cast<std::size_t>(num_active_out_)};
  }
  /// Human-readable reason of the last status, naming the offending input (allocates: not for the
  /// real-time path).
  std::string statusMessage() const;

 private:
  enum class Detail : std::uint8_t {
    kNone,
    kNotSized,
    kDimensionMismatch,
    kNonFiniteH,
    kNonFiniteG,
    kNonFiniteAeq,
    kNonFiniteBeq,
    kNonFiniteC,
    kBadLower,
    kBadUpper,
    kLowerAboveUpper,
    kBadLb,
    kBadUb,
    kLbAboveUb,
    kBadSettings,
    kNotPd,
    kInconsistentEquality,
    kZeroRowInfeasible,
    kDualUnbounded,
    kIterationLimit,
  };

  QpStatus run(const QpProblem& p, int num_warm);
  bool validate(const QpProblem& p);
  bool factorize(const QpProblem& p);
  // d_ = Jᵀn for the normal n of e (also left in np_ for general rows).
  void computeD(const QpProblem& p, const ActiveConstraint& e);
  double normalDot(const QpProblem& p, const ActiveConstraint& e, const Eigen::VectorXd& v) const;
  double rhs(const QpProblem& p, const ActiveConstraint& e) const;
  double rowScale(const ActiveConstraint& e) const;
  bool isDependent() const;
  void addActive(const ActiveConstraint& e, double multiplier);
  void dropActive(int k);
  void pointFromActive(const QpProblem& p);
  void setRowActive(const ActiveConstraint& e, bool active);
  void setExcused(const ActiveConstraint& e, bool excused);
  bool recheckExcused(const QpProblem& p);
  void finish(const QpProblem& p);
  QpStatus fail(QpStatus s, Detail d, int index) {
    status_ = s;
    detail_ = d;
    detail_index_ = index;
    return s;
  }

  QpSettings settings_;
  int n_ = -1, n_eq_ = 0, n_ineq_ = 0;

  Eigen::MatrixXd J_;  // n x n, J = L⁻ᵀQ
  Eigen::MatrixXd R_;  // n x n, top-left q x q upper triangular
  // Factorisation cache: lower triangle of the last factorised H, its L⁻ᵀ and the settings used.
  Eigen::MatrixXd factor_h_, factor_j_;
  double factor_rho_ = 0.0;
  double factor_pd_tolerance_ = 0.0;
  bool factor_valid_ = false;
  Eigen::VectorXd x_, x0_, d_, z_, r_, np_, work_, u_;
  Eigen::VectorXd cx_, row_norm_;
  Eigen::VectorXd lambda_eq_, lambda_ineq_, lambda_bound_;
  std::vector<ActiveConstraint> active_;      // capacity n, first q_ used
  std::vector<ActiveConstraint> warm_;        // capacity n
  std::vector<ActiveConstraint> skipped_eq_;  // dependent equalities to check, capacity n_eq+n_ineq+n
  std::vector<ActiveConstraint> active_out_;  // capacity n
  std::vector<std::uint8_t> ineq_state_;      // per C row: free, active, zero row, excused (see .cpp)
  std::vector<std::uint8_t> bound_active_;    // per variable
  int q_ = 0;
  int num_skipped_ = 0;
  int num_active_out_ = 0;
  int num_excused_ = 0;             // constraints accepted as satisfied up to rounding (see run())
  double excused_tolerance_ = 0.0;  // the largest rounding level they were accepted at

  QpStatus status_ = QpStatus::kInvalidInput;
  Detail detail_ = Detail::kNotSized;
  int detail_index_ = -1;
  int iterations_ = 0;
  int warm_added_ = 0;
  double objective_ = 0.0;
  double max_violation_ = 0.0;
};

}  // namespace toro::qp
