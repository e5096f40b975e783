// Proves that QpSolver::solve performs no heap allocation once sized. This executable interposes
// the C allocator (malloc & co.; operator new and Eigen both end up there) and counts calls made
// while counting is switched on.
#include "qp_test_support.hpp"
#include "toro/qp/qp_solver.hpp"

#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <random>

using toro::testing::g_allocations;
using toro::testing::g_counting;

namespace toro::qp {
namespace {

// Counts allocations made while the object lives.
class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

TEST(QpAlloc, CounterSeesOperatorNewAndEigenAllocations) {
  long seen = 0;
  {
    AllocationCounter counter;
    auto p = std::make_unique<double>(1.0);
    Eigen::VectorXd v(100);
    v.setOnes();
    seen = counter.count();
    EXPECT_EQ(v.sum() + *p, 101.0);
  }
  EXPECT_GE(seen, 2);
}

TEST(QpAlloc, SolveDoesNotAllocateOnceSized) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 60; ++trial) {
    test::RandomProblemSpec spec;
    spec.n = 2 + trial % 40;
    spec.n_eq = trial % (spec.n / 2 + 1);
    spec.n_ineq = (trial * 7) % (3 * spec.n + 1);
    QpProblem p = test::randomFeasibleProblem(rng, spec);
    QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
    const QpStatus first = s.solve(p);
    ASSERT_EQ(first, QpStatus::kOptimal);
    QpStatus cold, warm, explicit_warm, limited;
    long allocations = 0;
    std::vector<ActiveConstraint> previous(s.activeSet().begin(), s.activeSet().end());
    {
      AllocationCounter counter;
      cold = s.solve(p);
      p.g *= 1.01;
      p.H *= 1.01;  // a new factorisation (the cached one no longer matches)
      warm = s.solveWarm(p);
      explicit_warm = s.solve(p, previous);
      s.settings().max_iterations = 1;
      limited = s.solve(p);
      s.settings().max_iterations = 1000;
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << "trial " << trial;
    EXPECT_EQ(cold, QpStatus::kOptimal);
    EXPECT_EQ(warm, QpStatus::kOptimal);
    EXPECT_EQ(explicit_warm, QpStatus::kOptimal);
    EXPECT_TRUE(limited == QpStatus::kIterationLimit || limited == QpStatus::kOptimal);
  }
}

// Nearly parallel active rows drive the solver into its rounding-level acceptance path (visible as
// maxViolation() above the feasibility tolerance); that path must not allocate either.
TEST(QpAlloc, IllConditionedActiveSetsDoNotAllocate) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  int accepted_at_rounding_level = 0;
  for (int trial = 0; trial < 300; ++trial) {
    test::RandomProblemSpec spec;
    spec.n = 3 + trial % 25;
    spec.n_eq = trial % 3;
    spec.n_ineq = 2 * spec.n;
    spec.degenerate = false;
    Eigen::VectorXd xf;
    QpProblem p = test::randomFeasibleProblem(rng, spec, &xf);
    const int half = spec.n_ineq / 2;
    for (int i = half; i < spec.n_ineq; ++i) {
      for (int k = 0; k < spec.n; ++k) p.C(i, k) = 1.3 * p.C(i - half, k) + 1e-6 * gauss(rng);
      p.lower(i) = p.C.row(i).dot(xf) - (trial % 2 == 1 ? 0.0 : 0.1);
      p.upper(i) = std::numeric_limits<double>::infinity();
    }
    QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
    QpStatus status;
    long allocations = 0;
    {
      AllocationCounter counter;
      status = s.solve(p);
      allocations = counter.count();
    }
    ASSERT_EQ(allocations, 0) << "trial " << trial;
    ASSERT_EQ(status, QpStatus::kOptimal) << "trial " << trial;
    if (s.maxViolation() > s.settings().feasibility_tolerance) ++accepted_at_rounding_level;
  }
  EXPECT_GT(accepted_at_rounding_level, 0);
}

TEST(QpAlloc, FailureStatusesDoNotAllocate) {
  QpSolver s(2, 1, 2);
  QpProblem infeasible(2, 1, 2), invalid(2, 1, 2), indefinite(2, 1, 2), wrong_size(3, 1, 2);
  infeasible.C << 1.0, 1.0, 1.0, 1.0;
  infeasible.lower(0) = 1.0;
  infeasible.upper(1) = 0.0;
  invalid.g(0) = std::numeric_limits<double>::quiet_NaN();
  indefinite.H(1, 1) = -1.0;
  QpStatus a, b, c, d;
  long allocations = 0;
  {
    AllocationCounter counter;
    a = s.solve(infeasible);
    b = s.solve(invalid);
    c = s.solve(indefinite);
    d = s.solveWarm(wrong_size);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(a, QpStatus::kInfeasible);
  EXPECT_EQ(b, QpStatus::kInvalidInput);
  EXPECT_EQ(c, QpStatus::kNotPositiveDefinite);
  EXPECT_EQ(d, QpStatus::kInvalidInput);
}

}  // namespace
}  // namespace toro::qp
