// Test helpers for toro_qp: random feasible problems, KKT residuals, brute-force reference solver.
#pragma once

#include "toro/qp/qp_solver.hpp"

#include <Eigen/Core>

#include <optional>
#include <random>

namespace toro::qp::test {

struct RandomProblemSpec {
  int n = 4;
  int n_eq = 0;
  int n_ineq = 0;
  bool bounds = true;         // finite simple bounds on some variables
  bool degenerate = true;     // duplicated rows, rows with lower == upper, redundant equalities
  double hessian_cond = 1e3;  // rough condition number of H
};

/// A problem that is feasible by construction (a random point satisfies every constraint) with a
/// cost pulling away from that point, so that many constraints end up active.
QpProblem randomFeasibleProblem(std::mt19937_64& rng, const RandomProblemSpec& spec,
                                  Eigen::VectorXd* feasible_point = nullptr);

struct KktResiduals {
  double stationarity = 0.0;  // ‖Hx + g − A_eqᵀλ_eq − Cᵀλ_ineq − λ_b‖∞ / (1 + ‖g‖∞ + ‖H‖max‖x‖∞)
  double primal = 0.0;           // largest constraint violation
  double dual = 0.0;             // largest multiplier of the wrong sign (or on an infinite side)
  double complementarity = 0.0;  // largest |λ_i|·distance to the side its sign selects
};

KktResiduals kktResiduals(const QpProblem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda_eq,
                           const Eigen::VectorXd& lambda_ineq, const Eigen::VectorXd& lambda_bound);

/// Reference solution by enumerating every active set (each row / bound: inactive, lower or upper)
/// and solving the equality-constrained KKT system; returns the feasible, dual-feasible point with the
/// lowest cost, or nullopt when none exists. Exponential: only for n ≤ 4 and a handful of constraints.
std::optional<Eigen::VectorXd> bruteForceSolve(const QpProblem& p, double tol = 1e-9);

/// ½xᵀHx + gᵀx with the full H.
double qpCost(const QpProblem& p, const Eigen::VectorXd& x);

}  // namespace toro::qp::test
