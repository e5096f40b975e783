#include "toro/qp/qp_solver.hpp"
#include "qp_test_support.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace toro::qp {
namespace {

using test::kktResiduals;
using test::randomFeasibleProblem;
using test::RandomProblemSpec;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

void expectKkt(const QpProblem& p, const QpSolver& s, double tol, const std::string& what) {
  const test::KktResiduals r =
      kktResiduals(p, s.x(), s.eqMultipliers(), s.ineqMultipliers(), s.boundMultipliers());
  EXPECT_LE(r.stationarity, tol) << what;
  EXPECT_LE(r.primal, tol) << what;
  EXPECT_LE(s.maxViolation(), s.settings().feasibility_tolerance) << what;
  EXPECT_LE(r.dual, tol) << what;
  EXPECT_LE(r.complementarity, tol) << what;
}

// Projection onto the non-negative orthant: x = max(a, 0), and the bound multiplier is
// λ = Hx + g = x − a ≥ 0 on the lower side; the same through C rows on the upper side gives λ ≤ 0.
TEST(QpSolver, ProjectionHasDocumentedMultiplierSigns) {
  QpProblem p(3, 0, 3);
  const Eigen::Vector3d a(1.5, -2.0, 0.25);
  p.g = -a;
  p.lb.setZero();
  p.C.setIdentity();
  p.upper << 1.0, 1.0, 1.0;  // x ≤ 1 through C
  QpSolver s(3, 0, 3);
  ASSERT_EQ(s.solve(p), QpStatus::kOptimal) << s.statusMessage();
  EXPECT_NEAR(s.x()(0), 1.0, 1e-14);
  EXPECT_NEAR(s.x()(1), 0.0, 1e-14);
  EXPECT_NEAR(s.x()(2), 0.25, 1e-14);
  EXPECT_NEAR(s.boundMultipliers()(1), 2.0, 1e-14);  // lower side active: ≥ 0
  EXPECT_NEAR(s.ineqMultipliers()(0), -0.5, 1e-14);  // upper side active: ≤ 0
  EXPECT_EQ(s.boundMultipliers()(0), 0.0);
  EXPECT_EQ(s.ineqMultipliers()(2), 0.0);
  EXPECT_NEAR(s.objective(), 0.5 * (1.0 + 0.0 + 0.0625) - (1.5 + 0.0625), 1e-14);
  ASSERT_EQ(s.activeSet().size(), 2u);
  const ActiveConstraint lower_x1{ConstraintKind::kBound, 1, ActiveSide::kLower};
  const ActiveConstraint upper_row0{ConstraintKind::kInequality, 0, ActiveSide::kUpper};
  EXPECT_NE(std::find(s.activeSet().begin(), s.activeSet().end(), lower_x1), s.activeSet().end());
  EXPECT_NE(std::find(s.activeSet().begin(), s.activeSet().end(), upper_row0), s.activeSet().end());
}

// Equality-constrained least distance: min ½‖x‖² s.t. aᵀx = b has x = a b/‖a‖², λ = b/‖a‖².
TEST(QpSolver, EqualityOnlyMatchesClosedForm) {
  QpProblem p(4, 1, 0);
  const Eigen::Vector4d a(1.0, -2.0, 0.5, 3.0);
  p.A_eq.row(0) = a.transpose();
  p.b_eq(0) = 2.0;
  QpSolver s(4, 1, 0);
  ASSERT_EQ(s.solve(p), QpStatus::kOptimal);
  EXPECT_LT((s.x() - a * 2.0 / a.squaredNorm()).norm(), 1e-14);
  EXPECT_NEAR(s.eqMultipliers()(0), 2.0 / a.squaredNorm(), 1e-14);
  EXPECT_EQ(s.iterations(), 0);
}

TEST(QpSolver, RandomFeasibleProblemsSatisfyKkt) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<int> pick(0, 1 << 30);
  int solved = 0, active_total = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    RandomProblemSpec spec;
    // Mostly small and medium problems, every 10th one large.
    spec.n = trial % 10 == 0 ? 30 + pick(rng) % 31 : 2 + pick(rng) % 20;
    spec.n_eq = pick(rng) % (spec.n / 2 + 1);
    spec.n_ineq = pick(rng) % (3 * spec.n + 1);
    spec.bounds = pick(rng) % 4 != 0;
    spec.degenerate = pick(rng) % 2 == 0;
    spec.hessian_cond = trial % 3 == 0 ? 1e5 : 1e2;
    const QpProblem p = randomFeasibleProblem(rng, spec);
    QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
    const QpStatus st = s.solve(p);
    const std::string what = "trial " + std::to_string(trial) + " n=" + std::to_string(spec.n) +
                             " n_eq=" + std::to_string(spec.n_eq) + " n_ineq=" + std::to_string(spec.n_ineq);
    ASSERT_EQ(st, QpStatus::kOptimal) << what << ": " << s.statusMessage();
    expectKkt(p, s, 1e-8, what);
    // The reported active set is exactly the set of non-equality constraints holding a multiplier.
    for (const ActiveConstraint& e : s.activeSet()) {
      if (e.kind == ConstraintKind::kInequality && e.side != ActiveSide::kEqual) {
        const double v = p.C.row(e.index).dot(s.x());
        EXPECT_NEAR(v, e.side == ActiveSide::kLower ? p.lower(e.index) : p.upper(e.index),
                    1e-8 * std::max(1.0, std::abs(v)))
            << what;
      }
    }
    ++solved;
    active_total += static_cast<int>(s.activeSet().size());
  }
  EXPECT_EQ(solved, 3000);
  // The generator must exercise the active-set machinery, not just unconstrained minima.
  EXPECT_GT(active_total, 3000 * 3);
}

TEST(QpSolver, MatchesBruteForceEnumerationOnSmallProblems) {
  std::mt19937_64 rng(777);
  std::uniform_int_distribution<int> pick(0, 1 << 30);
  int compared = 0, skipped = 0;
  for (int trial = 0; trial < 600; ++trial) {
    RandomProblemSpec spec;
    spec.n = 1 + pick(rng) % 4;
    spec.n_eq = pick(rng) % 2 == 0 ? 0 : pick(rng) % (spec.n / 2 + 1);
    spec.n_ineq = pick(rng) % 6;
    spec.bounds = pick(rng) % 2 == 0;
    spec.degenerate = trial % 3 == 0;  // duplicated rows, lower == upper rows, fixed variables
    spec.hessian_cond = 1e2;
    const QpProblem p = randomFeasibleProblem(rng, spec);
    const auto reference = test::bruteForceSolve(p);
    QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
    ASSERT_EQ(s.solve(p), QpStatus::kOptimal) << "trial " << trial << ": " << s.statusMessage();
    if (!reference.has_value()) {
      // Only possible when the equalities alone are linearly dependent: every KKT matrix is singular.
      ASSERT_TRUE(spec.degenerate) << "trial " << trial;
      ++skipped;
      continue;
    }
    EXPECT_LT((s.x() - *reference).lpNorm<Eigen::Infinity>(), 1e-9) << "trial " << trial;
    EXPECT_NEAR(s.objective(), test::qpCost(p, *reference), 1e-9 * (1.0 + std::abs(s.objective())));
    ++compared;
  }
  EXPECT_GE(compared, 550);
  EXPECT_EQ(compared + skipped, 600);
}

// Every row passes through one point and the cost pulls onto it: heavily degenerate vertex, many
// duplicated rows (sign patterns), the classic setting for cycling.
TEST(QpSolver, HeavilyDegenerateVertex) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 2 + trial % 20, m = 3 * n;
    QpProblem p(n, 0, m);
    QpSolver s(n, 0, m);
    Eigen::VectorXd xf(n);
    for (int i = 0; i < n; ++i) xf(i) = gauss(rng);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) p.C(i, j) = trial % 2 == 0 ? gauss(rng) : (gauss(rng) > 0 ? 1.0 : -1.0);
      p.lower(i) = p.C.row(i).dot(xf);
    }
    for (int i = 0; i < n; ++i) p.g(i) = 5.0 * gauss(rng) - xf(i);
    ASSERT_EQ(s.solve(p), QpStatus::kOptimal) << "trial " << trial << ": " << s.statusMessage();
    expectKkt(p, s, 1e-9, "degenerate vertex trial " + std::to_string(trial));
  }
}

// Nearly parallel rows (relative difference 1e-6 .. 1e-9) both active make the active set
// ill-conditioned (multipliers up to ~1e9). The infeasibility certificate is then dominated by
// rounding; the solver must not call such feasible problems Infeasible, and the residuals must stay
// at the rounding level of the multipliers.
TEST(QpSolver, NearlyParallelActiveRowsAreNotReportedInfeasible) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  int ill_conditioned = 0;
  for (double eps : {1e-6, 1e-9}) {
    for (int trial = 0; trial < 600; ++trial) {
      RandomProblemSpec spec;
      spec.n = 3 + trial % 25;
      spec.n_eq = trial % 3;
      spec.n_ineq = 2 * spec.n;
      spec.degenerate = false;
      Eigen::VectorXd xf;
      QpProblem p = randomFeasibleProblem(rng, spec, &xf);
      const int half = spec.n_ineq / 2;
      for (int i = half; i < spec.n_ineq; ++i) {  // row i ≈ 1.3 · row (i − half), still feasible at xf
        for (int k = 0; k < spec.n; ++k) p.C(i, k) = 1.3 * p.C(i - half, k) + eps * gauss(rng);
        const double cx = p.C.row(i).dot(xf);
        p.lower(i) = cx - (trial % 2 == 1 ? 0.0 : 0.1);
        p.upper(i) = trial % 3 == 0 ? cx + 0.2 : kInf;
      }
      QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
      ASSERT_EQ(s.solve(p), QpStatus::kOptimal)
          << "eps " << eps << " trial " << trial << ": " << s.statusMessage();
      const double lambda_max = std::max({1.0, s.ineqMultipliers().lpNorm<Eigen::Infinity>(),
                                          s.eqMultipliers().lpNorm<Eigen::Infinity>(),
                                          s.boundMultipliers().lpNorm<Eigen::Infinity>()});
      if (lambda_max > 1e4) ++ill_conditioned;
      const test::KktResiduals r =
          kktResiduals(p, s.x(), s.eqMultipliers(), s.ineqMultipliers(), s.boundMultipliers());
      const std::string what = "eps " + std::to_string(eps) + " trial " + std::to_string(trial);
      // Rounding bounds for an active set of condition ~1/eps: multipliers carry a relative error of
      // about cond·1e-16 (≤ 1e-6 here, times the row norms ≲ 10); constraints may be accepted up to
      // the certificate's rounding level, ~1e-14·|multipliers|·|bounds|.
      const Eigen::MatrixXd H = p.H.selfadjointView<Eigen::Lower>();
      const double stat_scale = 1.0 + p.g.lpNorm<Eigen::Infinity>() + (H * s.x()).lpNorm<Eigen::Infinity>();
      const double relative_error = 1e-16 / eps;
      EXPECT_LE(r.stationarity * stat_scale, 1e-9 + 10.0 * relative_error * lambda_max) << what;
      // A residual above the feasibility tolerance is only allowed at rounding level and must be
      // reported by maxViolation().
      EXPECT_LE(r.primal, 1e-4) << what;
      EXPECT_GE(s.maxViolation() * 10.0 * (1.0 + p.C.lpNorm<Eigen::Infinity>()), r.primal) << what;
      EXPECT_LE(r.dual, 0.0) << what;
      EXPECT_LE(r.complementarity, 1e-9 + 10.0 * relative_error * lambda_max) << what;
    }
  }
  EXPECT_GT(ill_conditioned, 100);  // the family really is ill-conditioned
}

TEST(QpSolver, DegenerateDuplicateConstraintsAtTheOptimum) {
  // x0 ≥ 0 stated three times (bound, row, scaled row) plus x0 + x1 ≥ 0, cost pulls to (-1, -1).
  QpProblem p(2, 0, 3);
  p.g << 1.0, 1.0;
  p.lb(0) = 0.0;
  p.C << 1.0, 0.0, 3.0, 0.0, 1.0, 1.0;
  p.lower << 0.0, 0.0, 0.0;
  QpSolver s(2, 0, 3);
  ASSERT_EQ(s.solve(p), QpStatus::kOptimal) << s.statusMessage();
  EXPECT_LT((s.x() - Eigen::Vector2d(0.0, 0.0)).norm(), 1e-12);
  expectKkt(p, s, 1e-12, "duplicates");
}

TEST(QpSolver, DetectsInfeasibleProblems) {
  QpSolver s2(2, 0, 2);
  {  // contradictory rows: x0 + x1 ≥ 1 and x0 + x1 ≤ 0
    QpProblem p(2, 0, 2);
    p.C << 1.0, 1.0, 1.0, 1.0;
    p.lower(0) = 1.0;
    p.upper(1) = 0.0;
    EXPECT_EQ(s2.solve(p), QpStatus::kInfeasible);
    EXPECT_NE(s2.statusMessage().find("row"), std::string::npos) << s2.statusMessage();
  }
  {  // contradictory bounds vs row: 0 ≤ x ≤ 1 but x0 + x1 ≥ 3
    QpProblem p(2, 0, 2);
    p.lb.setZero();
    p.ub.setOnes();
    p.C << 1.0, 1.0, 0.0, 0.0;
    p.lower(0) = 3.0;
    EXPECT_EQ(s2.solve(p), QpStatus::kInfeasible);
  }
  {  // zero row with 0 outside its interval
    QpProblem p(2, 0, 2);
    p.C.row(0) << 1.0, 0.0;
    p.lower(1) = 0.5;
    EXPECT_EQ(s2.solve(p), QpStatus::kInfeasible);
    EXPECT_NE(s2.statusMessage().find("row 1 of C is zero"), std::string::npos) << s2.statusMessage();
  }
  {  // inconsistent equalities
    QpSolver s(3, 2, 0);
    QpProblem p(3, 2, 0);
    p.A_eq << 1.0, 2.0, 3.0, 2.0, 4.0, 6.0;
    p.b_eq << 1.0, 3.0;
    EXPECT_EQ(s.solve(p), QpStatus::kInfeasible);
    EXPECT_NE(s.statusMessage().find("row 1 of A_eq"), std::string::npos) << s.statusMessage();
    p.b_eq << 1.0, 2.0;  // consistent redundant equalities are fine
    EXPECT_EQ(s.solve(p), QpStatus::kOptimal) << s.statusMessage();
    expectKkt(p, s, 1e-12, "redundant equalities");
  }
  // x0 + x1 = sum with 0 ≤ x ≤ upper.
  struct EqualityAgainstBounds {
    const char* what;
    double upper, sum;
  };
  for (const auto& [what, upper, sum] : {
           EqualityAgainstBounds{"equality against fixed variables (lb == ub = 0)", 0.0, 1.0},
           EqualityAgainstBounds{"empty polytope from an equality and bounds", 1.0, 10.0},
       }) {
    QpSolver s(2, 1, 0);
    QpProblem p(2, 1, 0);
    p.lb.setZero();
    p.ub.setConstant(upper);
    p.A_eq << 1.0, 1.0;
    p.b_eq << sum;
    EXPECT_EQ(s.solve(p), QpStatus::kInfeasible) << what;
  }
}

// Random Farkas certificates: cᵢᵀx ≤ 1 for random cᵢ and Σαᵢcᵢᵀx ≥ Σαᵢ + gap with αᵢ > 0 cannot
// hold together, whatever the cost. A gap of 1e-6 is far above rounding, so it must not be
// mistaken for the rounding-level acceptance of ill-conditioned active sets.
TEST(QpSolver, DetectsRandomEmptyPolytopes) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.1, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const double gap = trial % 2 == 0 ? 1.0 : 1e-6;
    const int n = 2 + trial % 15;
    const int m = 1 + trial % 20;
    QpProblem p(n, 0, m + 1);
    QpSolver s(n, 0, m + 1);
    Eigen::VectorXd combo = Eigen::VectorXd::Zero(n);
    double combo_rhs = gap;
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) p.C(i, j) = gauss(rng);
      p.upper(i) = 1.0;
      const double alpha = unit(rng);
      combo += alpha * p.C.row(i).transpose();
      combo_rhs += alpha;
    }
    p.C.row(m) = combo.transpose();
    p.lower(m) = combo_rhs;
    for (int j = 0; j < n; ++j) p.g(j) = 10.0 * gauss(rng);
    EXPECT_EQ(s.solve(p), QpStatus::kInfeasible) << "trial " << trial;
    // The same rows without the certificate row are feasible (x = 0).
    p.lower(m) = -kInf;
    EXPECT_EQ(s.solve(p), QpStatus::kOptimal) << "trial " << trial;
  }
}

TEST(QpSolver, RejectsInvalidInputNamingIt) {
  QpSolver s(2, 1, 1);
  QpProblem base(2, 1, 1);
  base.A_eq << 1.0, 1.0;
  base.C << 1.0, -1.0;
  base.lower(0) = -1.0;
  base.upper(0) = 1.0;
  ASSERT_EQ(s.solve(base), QpStatus::kOptimal);

  struct Case {
    const char* expect;
    std::function<void(QpProblem&)> corrupt;
  };
  const std::vector<Case> cases = {
      {"H(1,0)", [](QpProblem& p) { p.H(1, 0) = kNan; }},
      {"g(1)", [](QpProblem& p) { p.g(1) = kInf; }},
      {"row 0 of A_eq", [](QpProblem& p) { p.A_eq(0, 1) = kNan; }},
      {"b_eq(0)", [](QpProblem& p) { p.b_eq(0) = kNan; }},
      {"row 0 of C", [](QpProblem& p) { p.C(0, 0) = -kInf; }},
      {"lower(0) is NaN", [](QpProblem& p) { p.lower(0) = kNan; }},
      {"upper(0) is NaN", [](QpProblem& p) { p.upper(0) = kNan; }},
      {"lower(0) > upper(0)", [](QpProblem& p) { p.lower(0) = 2.0; }},
      {"lb(1) is NaN", [](QpProblem& p) { p.lb(1) = kNan; }},
      {"ub(0) is NaN", [](QpProblem& p) { p.ub(0) = -kInf; }},
      {"lb(0) > ub(0)",
       [](QpProblem& p) {
         p.lb(0) = 1.0;
         p.ub(0) = 0.0;
       }},
      {"dimensions", [](QpProblem& p) { p.resize(3, 1, 1); }},
  };
  for (const Case& c : cases) {
    QpProblem p = base;
    c.corrupt(p);
    EXPECT_EQ(s.solve(p), QpStatus::kInvalidInput) << c.expect;
    EXPECT_NE(s.statusMessage().find(c.expect), std::string::npos) << s.statusMessage();
  }
  QpSolver unsized;
  EXPECT_EQ(unsized.solve(base), QpStatus::kInvalidInput);
  EXPECT_NE(unsized.statusMessage().find("not sized"), std::string::npos);
  s.settings().feasibility_tolerance = -1.0;
  EXPECT_EQ(s.solve(base), QpStatus::kInvalidInput);
}

TEST(QpSolver, ReportsNonPositiveDefiniteHessian) {
  QpSolver s(3, 0, 0);
  QpProblem p(3, 0, 0);
  p.H << 2.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0;  // indefinite
  EXPECT_EQ(s.solve(p), QpStatus::kNotPositiveDefinite);
  EXPECT_NE(s.statusMessage().find("not positive definite"), std::string::npos);
  // Rank-deficient positive semidefinite: H = vvᵀ.
  const Eigen::Vector3d v(1.0, 2.0, -1.0);
  p.H = v * v.transpose();
  p.g << 1.0, 0.0, 0.0;
  EXPECT_EQ(s.solve(p), QpStatus::kNotPositiveDefinite);
  // The documented regularisation solves min ½xᵀ(H + ρI)x + gᵀx instead.
  const double rho = 1e-3;
  s.settings().regularization = rho;
  ASSERT_EQ(s.solve(p), QpStatus::kOptimal);
  const Eigen::Matrix3d h_reg = p.H + rho * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d expected = -h_reg.llt().solve(p.g);
  EXPECT_LT((s.x() - expected).norm(), 1e-9 * expected.norm());
}

// The solver reuses its Cholesky factor when H is unchanged; any change to H's lower triangle (or
// to the regularisation) must be seen. A fresh solver never has a cached factor.
TEST(QpSolver, FactorisationCacheFollowsChangesOfH) {
  std::mt19937_64 rng(8);
  RandomProblemSpec spec;
  spec.n = 8;
  spec.n_eq = 2;
  spec.n_ineq = 0;  // the solution depends on every entry of H
  spec.bounds = false;
  QpProblem p = randomFeasibleProblem(rng, spec);
  QpSolver reused(8, 2, 0);
  ASSERT_EQ(reused.solve(p), QpStatus::kOptimal);
  auto fresh_x = [&](const QpProblem& q, double rho) {
    QpSolver fresh(8, 2, 0);
    fresh.settings().regularization = rho;
    EXPECT_EQ(fresh.solve(q), QpStatus::kOptimal);
    return Eigen::VectorXd(fresh.x());
  };
  ASSERT_EQ(reused.solve(p), QpStatus::kOptimal);  // cache hit: identical result
  EXPECT_EQ(reused.x(), fresh_x(p, 0.0));
  const Eigen::VectorXd original = reused.x();
  p.H(5, 2) += 0.05 * p.H(2, 2);
  p.H(2, 5) = p.H(5, 2);
  ASSERT_EQ(reused.solve(p), QpStatus::kOptimal);
  const Eigen::VectorXd changed = fresh_x(p, 0.0);
  EXPECT_EQ(reused.x(), changed);
  EXPECT_GT((changed - original).norm(), 1e-6);
  reused.settings().regularization = 0.5;
  ASSERT_EQ(reused.solve(p), QpStatus::kOptimal);
  EXPECT_EQ(reused.x(), fresh_x(p, 0.5));
  EXPECT_GT((reused.x() - changed).norm(), 1e-6);
  // Upper triangle is never read: changing it alone changes nothing.
  reused.settings().regularization = 0.0;
  p.H(0, 7) += 1.0;
  ASSERT_EQ(reused.solve(p), QpStatus::kOptimal);
  EXPECT_EQ(reused.x(), changed);
}

TEST(QpSolver, StopsAtIterationLimit) {
  // min ½‖x − a‖² with a = (-1, ..., -1) and x ≥ 0 through rows: n active constraints needed.
  const int n = 6;
  QpProblem p(n, 0, n);
  p.g.setOnes();
  p.C.setIdentity();
  p.lower.setZero();
  QpSolver s(n, 0, n);
  s.settings().max_iterations = 3;
  EXPECT_EQ(s.solve(p), QpStatus::kIterationLimit);
  EXPECT_EQ(s.iterations(), 3);
  EXPECT_EQ(s.activeSet().size(), 3u);
  // Continuing warm from the interrupted active set finishes the job within the same limit.
  EXPECT_EQ(s.solveWarm(p), QpStatus::kOptimal);
  EXPECT_LT(s.x().norm(), 1e-14);
  s.settings().max_iterations = n;
  EXPECT_EQ(s.solve(p), QpStatus::kOptimal);
  EXPECT_EQ(s.iterations(), n);
}

// A slowly drifting problem sequence (the controller's situation): warm start reproduces the cold
// solution with no more iterations.
TEST(QpSolver, WarmStartMatchesColdWithFewerIterations) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int family = 0; family < 20; ++family) {
    RandomProblemSpec spec;
    spec.n = 6 + family;
    spec.n_eq = family % 3;
    spec.n_ineq = 2 * spec.n;
    spec.degenerate = false;
    Eigen::VectorXd xf;
    QpProblem p = randomFeasibleProblem(rng, spec, &xf);
    // Drift the cost, the constraint rows (like Jacobians along a motion) and the bounds, keeping xf
    // feasible by keeping each side's margin to it.
    const QpProblem p0 = p;
    const Eigen::VectorXd margin_lo = p0.C * xf - p0.lower, margin_hi = p0.upper - p0.C * xf;
    const Eigen::VectorXd g_dir = Eigen::VectorXd::NullaryExpr(spec.n, [&] { return gauss(rng); });
    const Eigen::MatrixXd c_dir =
        Eigen::MatrixXd::NullaryExpr(spec.n_ineq, spec.n, [&] { return gauss(rng); });
    QpSolver cold(spec.n, spec.n_eq, spec.n_ineq), warm(spec.n, spec.n_eq, spec.n_ineq);
    int cold_total = 0, warm_total = 0;
    for (int step = 0; step < 50; ++step) {
      p.g = p0.g + 0.02 * step * g_dir.cwiseProduct(p0.g.cwiseAbs() + Eigen::VectorXd::Ones(spec.n));
      p.C = p0.C + 0.002 * step * c_dir;
      p.lower = p.C * xf - margin_lo;  // -inf stays -inf
      p.upper = p.C * xf + margin_hi;
      ASSERT_EQ(cold.solve(p), QpStatus::kOptimal);
      ASSERT_EQ(step == 0 ? warm.solve(p) : warm.solveWarm(p), QpStatus::kOptimal);
      EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(),
                1e-9 * (1.0 + cold.x().lpNorm<Eigen::Infinity>()))
          << "family " << family << " step " << step;
      EXPECT_LE(warm.iterations(), cold.iterations()) << "family " << family << " step " << step;
      expectKkt(p, warm, 1e-8, "warm");
      cold_total += cold.iterations();
      warm_total += warm.iterations();
    }
    EXPECT_LT(warm_total, cold_total) << "family " << family;
  }
}

TEST(QpSolver, WarmStartToleratesWrongOrStaleActiveSets) {
  std::mt19937_64 rng(5);
  RandomProblemSpec spec;
  spec.n = 10;
  spec.n_eq = 2;
  spec.n_ineq = 25;
  const QpProblem p = randomFeasibleProblem(rng, spec);
  QpSolver reference(10, 2, 25), s(10, 2, 25);
  ASSERT_EQ(reference.solve(p), QpStatus::kOptimal);
  // Every row on its lower side and every bound on its upper side, plus garbage entries.
  std::vector<ActiveConstraint> wrong;
  for (int i = 0; i < 25; ++i) wrong.push_back({ConstraintKind::kInequality, i, ActiveSide::kLower});
  for (int i = 0; i < 10; ++i) wrong.push_back({ConstraintKind::kBound, i, ActiveSide::kUpper});
  wrong.insert(wrong.begin(), {ConstraintKind::kInequality, 99, ActiveSide::kLower});
  wrong.insert(wrong.begin(), {ConstraintKind::kBound, -1, ActiveSide::kUpper});
  wrong.insert(wrong.begin(), {ConstraintKind::kEquality, 0, ActiveSide::kEqual});
  ASSERT_EQ(s.solve(p, wrong), QpStatus::kOptimal) << s.statusMessage();
  EXPECT_LT((s.x() - reference.x()).lpNorm<Eigen::Infinity>(), 1e-9);
  expectKkt(p, s, 1e-8, "wrong warm set");
  std::reverse(wrong.begin(), wrong.end());
  ASSERT_EQ(s.solve(p, wrong), QpStatus::kOptimal);
  EXPECT_LT((s.x() - reference.x()).lpNorm<Eigen::Infinity>(), 1e-9);
  // The exact previous active set needs no iteration at all.
  ASSERT_EQ(s.solve(p, reference.activeSet()), QpStatus::kOptimal);
  EXPECT_EQ(s.iterations(), 0);
  EXPECT_EQ(s.warmStartAdded(),
            static_cast<int>(reference.activeSet().size()) -
                static_cast<int>(
                    std::count_if(reference.activeSet().begin(), reference.activeSet().end(),
                                  [](const ActiveConstraint& e) { return e.side == ActiveSide::kEqual; })));
  EXPECT_LT((s.x() - reference.x()).lpNorm<Eigen::Infinity>(), 1e-12);
}

}  // namespace
}  // namespace toro::qp
