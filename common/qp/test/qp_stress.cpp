// qp_stress: long random campaign for toro_qp (not run by ctest). Solves random feasible problems
// (the generator of the unit tests) and random problems with nearly parallel rows, checks status and
// KKT residuals, and prints the worst residuals and iteration counts.
//
//   qp_stress [--trials N] [--cond C] [--seed S] [--max-n N]
// Exit status 0 when every problem is solved within the tolerances, 1 otherwise, 2 on bad flags.
#include "qp_test_support.hpp"
#include "toro/qp/qp_solver.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

namespace {

template <typename T>
bool parse(const char* text, T& out) {
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, out);
  return ec == std::errc() && ptr == end;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toro::qp;
  long trials = 20000;
  double cond = 1e6;
  unsigned long seed = 1;
  int max_n = 60;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const char* value = i + 1 < argc ? argv[i + 1] : nullptr;
    bool ok = value != nullptr;
    if (ok && flag == "--trials") {
      ok = parse(value, trials) && trials > 0;
    } else if (ok && flag == "--cond") {
      ok = parse(value, cond) && cond >= 1.0;
    } else if (ok && flag == "--seed") {
      ok = parse(value, seed);
    } else if (ok && flag == "--max-n") {
      ok = parse(value, max_n) && max_n >= 2;
    } else {
      std::fprintf(
          stderr,
          "qp_stress: unknown flag '%s' (flags: --trials N, --cond C >= 1, --seed S, --max-n N >= 2)\n",
          flag.c_str());
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "qp_stress: bad value '%s' for %s\n", value != nullptr ? value : "(missing)",
                   flag.c_str());
      return 2;
    }
    ++i;
  }

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, 1 << 30);
  std::normal_distribution<double> gauss(0.0, 1.0);
  long failures = 0, accepted_at_rounding = 0;
  int max_iterations = 0;
  double worst[4] = {0.0, 0.0, 0.0, 0.0};
  for (long t = 0; t < trials; ++t) {
    test::RandomProblemSpec spec;
    spec.n = 2 + pick(rng) % (max_n - 1);
    spec.n_eq = pick(rng) % (spec.n / 2 + 1);
    spec.n_ineq = pick(rng) % (3 * spec.n + 1);
    spec.bounds = pick(rng) % 4 != 0;
    spec.degenerate = pick(rng) % 2 == 0;
    spec.hessian_cond = cond;
    Eigen::VectorXd xf;
    QpProblem p = test::randomFeasibleProblem(rng, spec, &xf);
    const bool near_parallel = t % 10 == 9 && spec.n_ineq >= 2;
    if (near_parallel) {  // second half of the rows ≈ 1.3 × the first half
      const int half = spec.n_ineq / 2;
      for (int i = half; i < 2 * half; ++i) {
        for (int k = 0; k < spec.n; ++k) p.C(i, k) = 1.3 * p.C(i - half, k) + 1e-7 * gauss(rng);
        p.lower(i) = p.C.row(i).dot(xf);
        p.upper(i) = std::numeric_limits<double>::infinity();
      }
    }
    QpSolver s(spec.n, spec.n_eq, spec.n_ineq);
    const QpStatus status = s.solve(p);
    max_iterations = std::max(max_iterations, s.iterations());
    if (status != QpStatus::kOptimal) {
      ++failures;
      std::printf("trial %ld (n=%d n_eq=%d n_ineq=%d): %s\n", t, spec.n, spec.n_eq, spec.n_ineq,
                  s.statusMessage().c_str());
      continue;
    }
    if (s.maxViolation() > s.settings().feasibility_tolerance) ++accepted_at_rounding;
    if (near_parallel) continue;  // residuals there are bounded by conditioning, see the unit tests
    const test::KktResiduals r =
        test::kktResiduals(p, s.x(), s.eqMultipliers(), s.ineqMultipliers(), s.boundMultipliers());
    const double v[4] = {r.stationarity, r.primal, r.dual, r.complementarity};
    bool bad = false;
    for (int k = 0; k < 4; ++k) {
      worst[k] = std::max(worst[k], v[k]);
      bad = bad || v[k] > 1e-8;
    }
    if (bad) {
      ++failures;
      std::printf("trial %ld (n=%d): KKT residuals %.3g %.3g %.3g %.3g\n", t, spec.n, v[0], v[1], v[2], v[3]);
    }
  }
  std::printf(
      "qp_stress: %ld problems (cond %.3g, seed %lu, n <= %d): %ld failures, %ld accepted at rounding level; "
      "worst stationarity %.3g, primal %.3g, dual %.3g, complementarity %.3g; max iterations %d\n",
      trials, cond, seed, max_n, failures, accepted_at_rounding, worst[0], worst[1], worst[2], worst[3],
      max_iterations);
  return failures == 0 ? 0 : 1;
}
