// Goldfarb-Idnani dual active-set method; see qp_solver.hpp for the problem, conventions and the
// real-time promise. Notation follows the paper: H = LLᵀ, N = active normals (columns),
// L⁻¹N = Q[R; 0], J = L⁻ᵀQ = [J₁ J₂], z = J₂J₂ᵀn⁺ (primal step), r = R⁻¹J₁ᵀn⁺ (dual step).
// Every constraint is stored in the form nᵀx ≥ b: the upper side of a row c is -cᵀx ≥ -upper.
#include "toro/qp/qp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "toro/core/enum_table.hpp"

namespace toro::qp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Safety factor on the rounding error estimate of an infeasibility certificate (see run()).
constexpr double kCertificateNoiseFactor = 100.0;
// ineq_state_ / bound_active_ values.
constexpr std::uint8_t kFree = 0, kActive = 1, kZeroRow = 2, kExcused = 3;

bool isNan(double v) {
  return std::isnan(v);
}

// True when no entry is NaN or ±inf: x·0 is 0 for finite x and NaN otherwise. Branch-free with
// independent accumulators, several times faster than Eigen's allFinite() (which evaluates x − x).
bool allFinite(const double* data, Eigen::Index count) {
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  Eigen::Index k = 0;
  for (; k + 4 <= count; k += 4) {
    for (int a = 0; a < 4; ++a) acc[a] += data[k + a] * 0.0;
  }
  for (; k < count; ++k) acc[0] += data[k] * 0.0;
  return acc[0] + acc[1] + acc[2] + acc[3] == 0.0;
}

// Columns (a, b) ← (c·a + s·b, −s·a + c·b).
void rotateColumns(Eigen::MatrixXd& m, int a, int b, double c, double s) {
  double* pa = m.col(a).data();
  double* pb = m.col(b).data();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const double t1 = pa[i], t2 = pb[i];
    pa[i] = c * t1 + s * t2;
    pb[i] = -s * t1 + c * t2;
  }
}

// Constraint entries that keep a sign constraint on their multiplier (u ≥ 0).
bool isInequality(const ActiveConstraint& e) {
  return e.kind != ConstraintKind::kEquality && e.side != ActiveSide::kEqual;
}

}  // namespace

const char* toString(QpStatus status) noexcept {
  return core::enumEntry<QpStatus::kInvalidInput>(
      status, {"Optimal", "Infeasible", "IterationLimit", "NotPositiveDefinite", "InvalidInput"}, "Unknown");
}

void QpProblem::resize(int n, int n_eq, int n_ineq) {
  H = Eigen::MatrixXd::Identity(n, n);
  g = Eigen::VectorXd::Zero(n);
  A_eq = Eigen::MatrixXd::Zero(n_eq, n);
  b_eq = Eigen::VectorXd::Zero(n_eq);
  C = Eigen::MatrixXd::Zero(n_ineq, n);
  lower = Eigen::VectorXd::Constant(n_ineq, -kInf);
  upper = Eigen::VectorXd::Constant(n_ineq, kInf);
  lb = Eigen::VectorXd::Constant(n, -kInf);
  ub = Eigen::VectorXd::Constant(n, kInf);
}

void QpSolver::resize(int n, int n_eq, int n_ineq) {
  n = std::max(n, 0);
  n_eq = std::max(n_eq, 0);
  n_ineq = std::max(n_ineq, 0);
  n_ = n;
  n_eq_ = n_eq;
  n_ineq_ = n_ineq;
  J_.setZero(n, n);
  R_.setZero(n, n);
  factor_j_.setZero(n, n);
  factor_h_.setZero(n, n);
  factor_valid_ = false;
  for (Eigen::VectorXd* v : {&x_, &x0_, &d_, &z_, &r_, &np_, &work_, &u_, &lambda_bound_}) v->setZero(n);
  cx_.setZero(n_ineq);
  row_norm_.setZero(n_ineq);
  lambda_ineq_.setZero(n_ineq);
  lambda_eq_.setZero(n_eq);
  active_.assign(static_cast<std::size_t>(n), ActiveConstraint{});
  warm_.assign(static_cast<std::size_t>(n), ActiveConstraint{});
  active_out_.assign(static_cast<std::size_t>(n), ActiveConstraint{});
  skipped_eq_.assign(static_cast<std::size_t>(n_eq + n_ineq + n), ActiveConstraint{});
  ineq_state_.assign(static_cast<std::size_t>(n_ineq), 0);
  bound_active_.assign(static_cast<std::size_t>(n), 0);
  q_ = 0;
  num_skipped_ = 0;
  num_active_out_ = 0;
  iterations_ = 0;
  warm_added_ = 0;
  objective_ = 0.0;
  status_ = QpStatus::kInvalidInput;
  detail_ = Detail::kNotSized;
  detail_index_ = -1;
}

QpStatus QpSolver::solve(const QpProblem& problem) {
  return run(problem, 0);
}

QpStatus QpSolver::solveWarm(const QpProblem& problem) {
  const int count = std::min(num_active_out_, n_);
  std::copy_n(active_out_.begin(), count, warm_.begin());
  return run(problem, count);
}

QpStatus QpSolver::solve(const QpProblem& problem, std::span<const ActiveConstraint> warm_set) {
  // Copy first: warm_set may alias active_out_, which this solve overwrites.
  const int count = std::min(static_cast<int>(warm_set.size()), std::max(n_, 0));
  std::copy_n(warm_set.begin(), count, warm_.begin());
  return run(problem, count);
}

bool QpSolver::validate(const QpProblem& p) {
  if (n_ < 0) return fail(QpStatus::kInvalidInput, Detail::kNotSized, -1), false;
  const Eigen::Index n = n_;
  if (p.H.rows() != n || p.H.cols() != n || p.g.size() != n || p.A_eq.rows() != n_eq_ || p.A_eq.cols() != n ||
      p.b_eq.size() != n_eq_ || p.C.rows() != n_ineq_ || p.C.cols() != n || p.lower.size() != n_ineq_ ||
      p.upper.size() != n_ineq_ || p.lb.size() != n || p.ub.size() != n) {
    return fail(QpStatus::kInvalidInput, Detail::kDimensionMismatch, -1), false;
  }
  const QpSettings& s = settings_;
  if (s.max_iterations < 0 || !(s.feasibility_tolerance >= 0.0) || !(s.dependence_tolerance >= 0.0) ||
      !(s.pd_tolerance >= 0.0) || !(s.regularization >= 0.0) || !std::isfinite(s.feasibility_tolerance) ||
      !std::isfinite(s.dependence_tolerance) || !std::isfinite(s.pd_tolerance) ||
      !std::isfinite(s.regularization)) {
    return fail(QpStatus::kInvalidInput, Detail::kBadSettings, -1), false;
  }
  // Whole-matrix checks first (contiguous, fast); the offending entry is only located on failure.
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!allFinite(p.H.col(j).data() + j, n - j)) {
      for (Eigen::Index i = j; i < n; ++i) {
        if (!std::isfinite(p.H(i, j)))
          return fail(QpStatus::kInvalidInput, Detail::kNonFiniteH, int(i * n + j)), false;
      }
    }
    if (!std::isfinite(p.g(j))) return fail(QpStatus::kInvalidInput, Detail::kNonFiniteG, int(j)), false;
  }
  if (!allFinite(p.A_eq.data(), p.A_eq.size())) {
    for (Eigen::Index i = 0; i < n_eq_; ++i) {
      if (!p.A_eq.row(i).allFinite())
        return fail(QpStatus::kInvalidInput, Detail::kNonFiniteAeq, int(i)), false;
    }
  }
  for (Eigen::Index i = 0; i < n_eq_; ++i) {
    if (!std::isfinite(p.b_eq(i))) return fail(QpStatus::kInvalidInput, Detail::kNonFiniteBeq, int(i)), false;
  }
  if (!allFinite(p.C.data(), p.C.size())) {
    for (Eigen::Index i = 0; i < n_ineq_; ++i) {
      if (!p.C.row(i).allFinite()) return fail(QpStatus::kInvalidInput, Detail::kNonFiniteC, int(i)), false;
    }
  }
  for (Eigen::Index i = 0; i < n_ineq_; ++i) {
    const double l = p.lower(i), u = p.upper(i);
    if (isNan(l) || l == kInf) return fail(QpStatus::kInvalidInput, Detail::kBadLower, int(i)), false;
    if (isNan(u) || u == -kInf) return fail(QpStatus::kInvalidInput, Detail::kBadUpper, int(i)), false;
    if (l > u) return fail(QpStatus::kInvalidInput, Detail::kLowerAboveUpper, int(i)), false;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double l = p.lb(i), u = p.ub(i);
    if (isNan(l) || l == kInf) return fail(QpStatus::kInvalidInput, Detail::kBadLb, int(i)), false;
    if (isNan(u) || u == -kInf) return fail(QpStatus::kInvalidInput, Detail::kBadUb, int(i)), false;
    if (l > u) return fail(QpStatus::kInvalidInput, Detail::kLbAboveUb, int(i)), false;
  }
  return true;
}

// Cholesky H + ρI = LLᵀ (lower triangle of H only), then J = L⁻ᵀ, the initial J of the dual method
// (empty active set, Q = I). L is kept in R_, which is scratch until the first constraint enters.
bool QpSolver::factorize(const QpProblem& p) {
  const int n = n_;
  const double rho = settings_.regularization;
  // Same H (lower triangle, bit for bit) and ρ as the last factorisation: reuse J = L⁻ᵀ. The O(n²)
  // comparison is cheap next to the O(n³) factorisation, and constant Hessians are common (motion
  // optimizer, fixed contact sets).
  if (factor_valid_ && rho == factor_rho_ && settings_.pd_tolerance == factor_pd_tolerance_) {
    bool same = true;
    for (int j = 0; j < n && same; ++j) same = p.H.col(j).tail(n - j) == factor_h_.col(j).tail(n - j);
    if (same) {
      J_ = factor_j_;
      R_.setZero();
      return true;
    }
  }
  factor_valid_ = false;
  double max_diag = 0.0;
  for (int i = 0; i < n; ++i) max_diag = std::max(max_diag, p.H(i, i) + rho);
  const double min_pivot = settings_.pd_tolerance * max_diag;
  // Raw column-major loops: at these sizes (n ≲ 60) per-call overhead of vector expressions on short
  // segments dominates the flops.
  double* L = R_.data();
  double* J = J_.data();
  const double* H = p.H.data();
  const std::size_t ld = static_cast<std::size_t>(n);
  // Left-looking Cholesky, column j of L from column j of H's lower triangle.
  for (int j = 0; j < n; ++j) {
    double* lj = L + ld * j;
    const double* hj = H + ld * j;
    for (int i = j; i < n; ++i) lj[i] = hj[i];
    lj[j] += rho;
    for (int k = 0; k < j; ++k) {
      const double* lk = L + ld * k;
      const double a = lk[j];
      for (int i = j; i < n; ++i) lj[i] -= a * lk[i];
    }
    const double pivot = lj[j];
    if (!(pivot > min_pivot) || !(pivot > 0.0)) {
      fail(QpStatus::kNotPositiveDefinite, Detail::kNotPd, j);
      return false;
    }
    const double ljj = std::sqrt(pivot);
    const double inv = 1.0 / ljj;
    lj[j] = ljj;
    work_(j) = inv;  // 1/L_jj: the substitution below would otherwise be bound by division latency
    for (int i = j + 1; i < n; ++i) lj[i] *= inv;
  }
  // Column c of L⁻¹ by forward substitution (column-oriented), then J = L⁻ᵀ by an in-place transpose.
  for (int c = 0; c < n; ++c) {
    double* y = J + ld * c;
    for (int i = 0; i < n; ++i) y[i] = 0.0;
    y[c] = 1.0;
    for (int k = c; k < n; ++k) {
      const double* lk = L + ld * k;
      const double yk = y[k] * work_(k);
      y[k] = yk;
      for (int i = k + 1; i < n; ++i) y[i] -= yk * lk[i];
    }
  }
  for (int c = 0; c < n; ++c) {
    for (int i = c + 1; i < n; ++i) std::swap(J[ld * c + i], J[ld * i + c]);
  }
  R_.setZero();
  for (int j = 0; j < n; ++j) factor_h_.col(j).tail(n - j) = p.H.col(j).tail(n - j);
  factor_j_ = J_;
  factor_rho_ = rho;
  factor_pd_tolerance_ = settings_.pd_tolerance;
  factor_valid_ = true;
  return true;
}

void QpSolver::computeD(const QpProblem& p, const ActiveConstraint& e) {
  const double sign = e.side == ActiveSide::kUpper ? -1.0 : 1.0;
  switch (e.kind) {
    case ConstraintKind::kEquality:
      np_ = p.A_eq.row(e.index).transpose();
      d_.noalias() = J_.transpose() * np_;
      break;
    case ConstraintKind::kInequality:
      np_ = sign * p.C.row(e.index).transpose();
      d_.noalias() = J_.transpose() * np_;
      break;
    case ConstraintKind::kBound:
      // Jᵀe_i is row i of J: O(n) instead of a matrix-vector product.
      d_ = sign * J_.row(e.index).transpose();
      break;
  }
}

double QpSolver::normalDot(const QpProblem& p, const ActiveConstraint& e, const Eigen::VectorXd& v) const {
  const double sign = e.side == ActiveSide::kUpper ? -1.0 : 1.0;
  switch (e.kind) {
    case ConstraintKind::kEquality:
      return p.A_eq.row(e.index).dot(v);
    case ConstraintKind::kInequality:
      return sign * p.C.row(e.index).dot(v);
    case ConstraintKind::kBound:
      return sign * v(e.index);
  }
  return 0.0;
}

double QpSolver::rhs(const QpProblem& p, const ActiveConstraint& e) const {
  switch (e.kind) {
    case ConstraintKind::kEquality:
      return p.b_eq(e.index);
    case ConstraintKind::kInequality:
      return e.side == ActiveSide::kUpper ? -p.upper(e.index) : p.lower(e.index);
    case ConstraintKind::kBound:
      return e.side == ActiveSide::kUpper ? -p.ub(e.index) : p.lb(e.index);
  }
  return 0.0;
}

bool QpSolver::isDependent() const {
  const int m = n_ - q_;
  const double d2 = m > 0 ? d_.tail(m).norm() : 0.0;
  return d2 <= settings_.dependence_tolerance * d_.norm();
}

void QpSolver::setRowActive(const ActiveConstraint& e, bool active) {
  const std::uint8_t v = active ? kActive : kFree;
  if (e.kind == ConstraintKind::kInequality) ineq_state_[static_cast<std::size_t>(e.index)] = v;
  if (e.kind == ConstraintKind::kBound) bound_active_[static_cast<std::size_t>(e.index)] = v;
}

// Appends e (with d_ = Jᵀn already computed) to the active set: Givens rotations zero d_(q+1..n-1)
// while rotating the same columns of J, so that d_(0..q) becomes the new last column of R.
void QpSolver::addActive(const ActiveConstraint& e, double multiplier) {
  const int n = n_;
  for (int j = n - 1; j > q_; --j) {
    const double a = d_(j - 1), b = d_(j);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);  // entries are O(‖H⁻½‖·‖n‖): no overflow concern
    const double c = a / h, s = b / h;
    d_(j - 1) = h;
    d_(j) = 0.0;
    rotateColumns(J_, j - 1, j, c, s);
  }
  for (int i = 0; i <= q_; ++i) R_(i, q_) = d_(i);
  for (int i = q_ + 1; i < n; ++i) R_(i, q_) = 0.0;
  active_[static_cast<std::size_t>(q_)] = e;
  u_(q_) = multiplier;
  ++q_;
  setRowActive(e, true);
}

// Removes entry k: its column leaves R, which becomes upper Hessenberg from column k; Givens
// rotations on rows (j, j+1) restore the triangle, and the same rotations act on columns of J.
void QpSolver::dropActive(int k) {
  setRowActive(active_[static_cast<std::size_t>(k)], false);
  const int q = q_;
  for (int col = k; col < q - 1; ++col) {
    for (int i = 0; i <= col + 1; ++i) R_(i, col) = R_(i, col + 1);
    active_[static_cast<std::size_t>(col)] = active_[static_cast<std::size_t>(col + 1)];
    u_(col) = u_(col + 1);
  }
  for (int i = 0; i < n_; ++i) R_(i, q - 1) = 0.0;
  for (int j = k; j < q - 1; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);  // entries are O(‖H⁻½‖·‖n‖): no overflow concern
    const double c = a / h, s = b / h;
    for (int col = j; col < q - 1; ++col) {
      const double t1 = R_(j, col), t2 = R_(j + 1, col);
      R_(j, col) = c * t1 + s * t2;
      R_(j + 1, col) = -s * t1 + c * t2;
    }
    R_(j + 1, j) = 0.0;
    rotateColumns(J_, j, j + 1, c, s);
  }
  --q_;
}

// Minimum of the QP with the active constraints held as equalities, from the current factors:
// with x0 = -H⁻¹g and v = b_A - N_Aᵀx0,  x = x0 + J₁R⁻ᵀv  and  u = R⁻¹R⁻ᵀv.
void QpSolver::pointFromActive(const QpProblem& p) {
  const int q = q_;
  for (int j = 0; j < q; ++j) {
    const ActiveConstraint& e = active_[static_cast<std::size_t>(j)];
    double v = rhs(p, e) - normalDot(p, e, x0_);
    for (int k = 0; k < j; ++k) v -= R_(k, j) * r_(k);
    r_(j) = v / R_(j, j);
  }
  x_ = x0_;
  if (q > 0) x_.noalias() += J_.leftCols(q) * r_.head(q);
  for (int j = q - 1; j >= 0; --j) {
    double v = r_(j);
    for (int k = j + 1; k < q; ++k) v -= R_(j, k) * u_(k);
    u_(j) = v / R_(j, j);
  }
}

void QpSolver::setExcused(const ActiveConstraint& e, bool excused) {
  const std::uint8_t v = excused ? kExcused : kFree;
  if (e.kind == ConstraintKind::kInequality) ineq_state_[static_cast<std::size_t>(e.index)] = v;
  if (e.kind == ConstraintKind::kBound) bound_active_[static_cast<std::size_t>(e.index)] = v;
  num_excused_ += excused ? 1 : -1;
}

// Returns true (and frees them for the violation scan) when excused constraints are violated by
// more than the noise level they were excused at.
bool QpSolver::recheckExcused(const QpProblem& p) {
  bool freed = false;
  for (int i = 0; i < n_ineq_; ++i) {
    if (ineq_state_[static_cast<std::size_t>(i)] != kExcused) continue;
    const double v = p.C.row(i).dot(x_);
    if (p.lower(i) - v > excused_tolerance_ || v - p.upper(i) > excused_tolerance_) {
      setExcused({ConstraintKind::kInequality, i, ActiveSide::kLower}, false);
      freed = true;
    }
  }
  for (int i = 0; i < n_; ++i) {
    if (bound_active_[static_cast<std::size_t>(i)] != kExcused) continue;
    if (p.lb(i) - x_(i) > excused_tolerance_ || x_(i) - p.ub(i) > excused_tolerance_) {
      setExcused({ConstraintKind::kBound, i, ActiveSide::kLower}, false);
      freed = true;
    }
  }
  return freed;
}

void QpSolver::finish(const QpProblem& p) {
  lambda_eq_.setZero();
  lambda_ineq_.setZero();
  lambda_bound_.setZero();
  num_active_out_ = 0;
  for (int j = 0; j < q_; ++j) {
    const ActiveConstraint& e = active_[static_cast<std::size_t>(j)];
    const double value = e.side == ActiveSide::kUpper ? -u_(j) : u_(j);
    switch (e.kind) {
      case ConstraintKind::kEquality:
        lambda_eq_(e.index) = value;
        continue;
      case ConstraintKind::kInequality:
        lambda_ineq_(e.index) = value;
        break;
      case ConstraintKind::kBound:
        lambda_bound_(e.index) = value;
        break;
    }
    active_out_[static_cast<std::size_t>(num_active_out_++)] = e;
  }
  double obj = 0.0;
  for (int j = 0; j < n_; ++j) {
    double hx = 0.5 * p.H(j, j) * x_(j);
    for (int i = j + 1; i < n_; ++i) hx += p.H(i, j) * x_(i);
    obj += x_(j) * (hx + p.g(j));
  }
  objective_ = obj;

  // Largest residual in the units of the violation test (residual / max(1, ‖row‖)).
  double worst = 0.0;
  for (int i = 0; i < n_eq_; ++i) {
    const double residual = std::abs(p.A_eq.row(i).dot(x_) - p.b_eq(i));
    worst = std::max(worst, residual / std::max(1.0, p.A_eq.row(i).norm()));
  }
  if (n_ineq_ > 0) cx_.noalias() = p.C * x_;
  for (int i = 0; i < n_ineq_; ++i) {
    const double residual = std::max(p.lower(i) - cx_(i), cx_(i) - p.upper(i));
    worst = std::max(worst, residual / std::max(1.0, row_norm_(i)));
  }
  for (int i = 0; i < n_; ++i) worst = std::max({worst, p.lb(i) - x_(i), x_(i) - p.ub(i)});
  max_violation_ = worst;
}

QpStatus QpSolver::run(const QpProblem& p, int num_warm) {
  iterations_ = 0;
  warm_added_ = 0;
  detail_ = Detail::kNone;
  detail_index_ = -1;
  if (!validate(p)) return status_;
  if (!factorize(p)) return status_;

  const int n = n_;
  const double feas_tol = settings_.feasibility_tolerance;
  q_ = 0;
  num_skipped_ = 0;
  num_excused_ = 0;
  excused_tolerance_ = 0.0;
  std::fill(ineq_state_.begin(), ineq_state_.end(), 0);
  std::fill(bound_active_.begin(), bound_active_.end(), 0);

  // Unconstrained minimum x0 = -H⁻¹g = -JJᵀg.
  work_.noalias() = J_.transpose() * p.g;
  x0_.noalias() = J_ * work_;
  x0_ = -x0_;
  x_ = x0_;

  auto stop = [&](QpStatus s, Detail d, int index) {
    fail(s, d, index);
    finish(p);
    return s;
  };

  // Rows without coefficients are either always satisfied or make the problem infeasible.
  for (int i = 0; i < n_ineq_; ++i) {
    row_norm_(i) = p.C.row(i).norm();
    if (row_norm_(i) == 0.0) {
      ineq_state_[static_cast<std::size_t>(i)] = kZeroRow;
      if (p.lower(i) > feas_tol || p.upper(i) < -feas_tol)
        return stop(QpStatus::kInfeasible, Detail::kZeroRowInfeasible, i);
    }
  }

  // Equalities first; one dependent on earlier ones is only checked for consistency below.
  auto add_equality = [&](const ActiveConstraint& e) {
    computeD(p, e);
    if (isDependent()) {
      skipped_eq_[static_cast<std::size_t>(num_skipped_++)] = e;
      setRowActive(e, true);  // keeps it out of the violation scan
    } else {
      addActive(e, 0.0);
    }
  };
  for (int i = 0; i < n_eq_; ++i) add_equality({ConstraintKind::kEquality, i, ActiveSide::kEqual});
  for (int i = 0; i < n_ineq_; ++i) {
    if (ineq_state_[static_cast<std::size_t>(i)] == kFree && p.lower(i) == p.upper(i)) {
      add_equality({ConstraintKind::kInequality, i, ActiveSide::kEqual});
    }
  }
  for (int i = 0; i < n; ++i) {
    if (p.lb(i) == p.ub(i)) add_equality({ConstraintKind::kBound, i, ActiveSide::kEqual});
  }

  // Warm start: previously active inequalities enter the factorisation in their given order.
  for (int w = 0; w < num_warm; ++w) {
    const ActiveConstraint e = warm_[static_cast<std::size_t>(w)];
    if (e.side == ActiveSide::kEqual || q_ >= n) continue;
    if (e.kind == ConstraintKind::kInequality) {
      if (e.index < 0 || e.index >= n_ineq_ || ineq_state_[static_cast<std::size_t>(e.index)] != kFree)
        continue;
      const double bound = e.side == ActiveSide::kLower ? p.lower(e.index) : p.upper(e.index);
      if (!std::isfinite(bound)) continue;
    } else if (e.kind == ConstraintKind::kBound) {
      if (e.index < 0 || e.index >= n || bound_active_[static_cast<std::size_t>(e.index)] != kFree) continue;
      const double bound = e.side == ActiveSide::kLower ? p.lb(e.index) : p.ub(e.index);
      if (!std::isfinite(bound)) continue;
    } else {
      continue;
    }
    computeD(p, e);
    if (isDependent()) continue;
    addActive(e, 0.0);
    ++warm_added_;
  }
  pointFromActive(p);

  for (int k = 0; k < num_skipped_; ++k) {
    const ActiveConstraint& e = skipped_eq_[static_cast<std::size_t>(k)];
    const double scale = e.kind == ConstraintKind::kEquality     ? p.A_eq.row(e.index).norm()
                         : e.kind == ConstraintKind::kInequality ? row_norm_(e.index)
                                                                 : 1.0;
    if (std::abs(normalDot(p, e, x_) - rhs(p, e)) > feas_tol * std::max(1.0, scale)) {
      const int index = e.kind == ConstraintKind::kEquality     ? e.index
                        : e.kind == ConstraintKind::kInequality ? n_eq_ + e.index
                                                                : n_eq_ + n_ineq_ + e.index;
      return stop(QpStatus::kInfeasible, Detail::kInconsistentEquality, index);
    }
  }

  // A warm set whose multipliers are not all ≥ 0 is no S-pair: shed the most negative until it is.
  for (;;) {
    int worst = -1;
    double worst_u = 0.0;
    for (int j = 0; j < q_; ++j) {
      if (isInequality(active_[static_cast<std::size_t>(j)]) && u_(j) < worst_u) {
        worst_u = u_(j);
        worst = j;
      }
    }
    if (worst < 0) break;
    if (iterations_ >= settings_.max_iterations)
      return stop(QpStatus::kIterationLimit, Detail::kIterationLimit, -1);
    dropActive(worst);
    ++iterations_;
    pointFromActive(p);
  }

  // Main loop of the dual method.
  for (;;) {
    // Step 1: most violated constraint, violation measured as distance in x.
    ActiveConstraint cand{};
    double best = 0.0;
    bool found = false;
    if (n_ineq_ > 0) cx_.noalias() = p.C * x_;
    for (int i = 0; i < n_ineq_; ++i) {
      if (ineq_state_[static_cast<std::size_t>(i)] != kFree) continue;
      const double tol = feas_tol * std::max(1.0, row_norm_(i));
      const double vl = p.lower(i) - cx_(i), vu = cx_(i) - p.upper(i);
      if (vl > tol && vl / row_norm_(i) > best) {
        best = vl / row_norm_(i);
        cand = {ConstraintKind::kInequality, i, ActiveSide::kLower};
        found = true;
      } else if (vu > tol && vu / row_norm_(i) > best) {
        best = vu / row_norm_(i);
        cand = {ConstraintKind::kInequality, i, ActiveSide::kUpper};
        found = true;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (bound_active_[static_cast<std::size_t>(i)] != kFree) continue;
      const double vl = p.lb(i) - x_(i), vu = x_(i) - p.ub(i);
      if (vl > feas_tol && vl > best) {
        best = vl;
        cand = {ConstraintKind::kBound, i, ActiveSide::kLower};
        found = true;
      } else if (vu > feas_tol && vu > best) {
        best = vu;
        cand = {ConstraintKind::kBound, i, ActiveSide::kUpper};
        found = true;
      }
    }
    if (!found) {
      // Constraints excused as rounding noise must still hold to that noise level at the end.
      if (num_excused_ == 0 || !recheckExcused(p)) break;
      continue;
    }

    // Step 2: add cand, possibly after dropping constraints whose multipliers reach zero.
    double u_plus = 0.0;
    for (;;) {
      if (iterations_ >= settings_.max_iterations)
        return stop(QpStatus::kIterationLimit, Detail::kIterationLimit, -1);
      computeD(p, cand);
      const int q = q_;
      const int m = n - q;
      const double d2_norm = m > 0 ? d_.tail(m).norm() : 0.0;
      const bool has_primal_step = d2_norm > settings_.dependence_tolerance * d_.norm();
      for (int j = q - 1; j >= 0; --j) {
        double v = d_(j);
        for (int k = j + 1; k < q; ++k) v -= R_(j, k) * r_(k);
        r_(j) = v / R_(j, j);
      }
      // Partial (dual) step length t1: first inequality multiplier to reach zero.
      double t1 = kInf;
      int k_drop = -1;
      for (int j = 0; j < q; ++j) {
        if (isInequality(active_[static_cast<std::size_t>(j)]) && r_(j) > 0.0) {
          const double ratio = u_(j) / r_(j);
          if (ratio < t1) {
            t1 = ratio;
            k_drop = j;
          }
        }
      }
      // Full (primal) step length t2: makes cand active.
      double t2 = kInf;
      if (has_primal_step) {
        z_.noalias() = J_.rightCols(m) * d_.tail(m);
        const double s = normalDot(p, cand, x_) - rhs(p, cand);
        t2 = std::max(0.0, -s) / (d2_norm * d2_norm);
      }
      if (!has_primal_step && k_drop < 0) {
        // n⁺ = N r with r ≤ 0 on the inequalities is a Farkas certificate of infeasibility, unless
        // the violation is within the rounding error of that certificate. That happens on
        // ill-conditioned active sets (nearly parallel normals, multipliers ≫ 1): then the
        // constraint is accepted as satisfied for this solve instead of reporting Infeasible.
        const double violation = rhs(p, cand) - normalDot(p, cand, x_);
        double noise = std::abs(rhs(p, cand)) + std::abs(normalDot(p, cand, x_));
        for (int j = 0; j < q; ++j) {
          const ActiveConstraint& e = active_[static_cast<std::size_t>(j)];
          noise += std::abs(r_(j)) * (std::abs(rhs(p, e)) + std::abs(normalDot(p, e, x_)));
        }
        noise *= kCertificateNoiseFactor * std::numeric_limits<double>::epsilon();
        if (violation <= noise) {
          setExcused(cand, true);
          excused_tolerance_ = std::max(excused_tolerance_, noise);
          ++iterations_;
          break;
        }
        const int index = cand.kind == ConstraintKind::kInequality ? cand.index : n_ineq_ + cand.index;
        return stop(QpStatus::kInfeasible, Detail::kDualUnbounded, index);
      }
      const double t = std::min(t1, t2);
      if (has_primal_step) x_ += t * z_;
      for (int j = 0; j < q; ++j) {
        u_(j) -= t * r_(j);
        if (isInequality(active_[static_cast<std::size_t>(j)])) u_(j) = std::max(u_(j), 0.0);
      }
      u_plus += t;
      ++iterations_;
      if (has_primal_step && t2 <= t1) {
        addActive(cand, u_plus);  // d_ is still Jᵀn⁺: J has not changed since computeD
        break;
      }
      u_(k_drop) = 0.0;
      dropActive(k_drop);
    }
  }

  fail(QpStatus::kOptimal, Detail::kNone, -1);
  finish(p);
  return status_;
}

std::string QpSolver::statusMessage() const {
  std::ostringstream os;
  os << toString(status_);
  const int i = detail_index_;
  switch (detail_) {
    case Detail::kNone:
      break;
    case Detail::kNotSized:
      os << ": solver not sized (call resize(n, n_eq, n_ineq) first)";
      break;
    case Detail::kDimensionMismatch:
      os << ": problem dimensions differ from the solver's (n=" << n_ << ", n_eq=" << n_eq_
         << ", n_ineq=" << n_ineq_ << ")";
      break;
    case Detail::kNonFiniteH:
      os << ": H(" << (n_ > 0 ? i / n_ : 0) << "," << (n_ > 0 ? i % n_ : 0) << ") is NaN or Inf";
      break;
    case Detail::kNonFiniteG:
      os << ": g(" << i << ") is NaN or Inf";
      break;
    case Detail::kNonFiniteAeq:
      os << ": row " << i << " of A_eq holds NaN or Inf";
      break;
    case Detail::kNonFiniteBeq:
      os << ": b_eq(" << i << ") is NaN or Inf";
      break;
    case Detail::kNonFiniteC:
      os << ": row " << i << " of C holds NaN or Inf";
      break;
    case Detail::kBadLower:
      os << ": lower(" << i << ") is NaN or +inf";
      break;
    case Detail::kBadUpper:
      os << ": upper(" << i << ") is NaN or -inf";
      break;
    case Detail::kLowerAboveUpper:
      os << ": lower(" << i << ") > upper(" << i << ")";
      break;
    case Detail::kBadLb:
      os << ": lb(" << i << ") is NaN or +inf";
      break;
    case Detail::kBadUb:
      os << ": ub(" << i << ") is NaN or -inf";
      break;
    case Detail::kLbAboveUb:
      os << ": lb(" << i << ") > ub(" << i << ")";
      break;
    case Detail::kBadSettings:
      os << ": QpSettings hold a negative or non-finite value";
      break;
    case Detail::kNotPd:
      os << ": H (+ regularization) is not positive definite (Cholesky pivot " << i << ")";
      break;
    case Detail::kInconsistentEquality:
      if (i < n_eq_) {
        os << ": row " << i << " of A_eq contradicts the other equalities";
      } else if (i < n_eq_ + n_ineq_) {
        os << ": row " << (i - n_eq_) << " of C (lower == upper) contradicts the other equalities";
      } else {
        os << ": bound of x(" << (i - n_eq_ - n_ineq_) << ") (lb == ub) contradicts the other equalities";
      }
      break;
    case Detail::kZeroRowInfeasible:
      os << ": row " << i << " of C is zero but 0 is outside [lower, upper]";
      break;
    case Detail::kDualUnbounded:
      if (i < n_ineq_) {
        os << ": row " << i << " of C cannot be satisfied together with the active constraints";
      } else {
        os << ": bound of x(" << (i - n_ineq_)
           << ") cannot be satisfied together with the active constraints";
      }
      break;
    case Detail::kIterationLimit:
      os << ": " << settings_.max_iterations << " iterations reached";
      break;
  }
  return os.str();
}

}  // namespace toro::qp
