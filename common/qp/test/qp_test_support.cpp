#include "qp_test_support.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace toro::qp::test {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

QpProblem randomFeasibleProblem(std::mt19937_64& rng, const RandomProblemSpec& spec,
                                  Eigen::VectorXd* feasible_point) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto randn = [&](int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int j = 0; j < cols; ++j)
      for (int i = 0; i < rows; ++i) m(i, j) = gauss(rng);
    return m;
  };
  const int n = spec.n;
  QpProblem p(n, spec.n_eq, spec.n_ineq);

  // H = Q diag(e) Qᵀ with eigenvalues log-uniform over [scale/cond, scale].
  // Random orthogonal Q by modified Gram-Schmidt (a Gaussian matrix is full rank almost surely).
  Eigen::MatrixXd q = randn(n, n);
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < j; ++k) q.col(j) -= q.col(k).dot(q.col(j)) * q.col(k);
    q.col(j).normalize();
  }
  const double scale = std::pow(10.0, -1.0 + 3.0 * unit(rng));
  Eigen::VectorXd eig(n);
  for (int i = 0; i < n; ++i) eig(i) = scale * std::pow(spec.hessian_cond, -unit(rng));
  p.H = q * eig.asDiagonal() * q.transpose();
  p.H = 0.5 * (p.H + p.H.transpose()).eval();

  const Eigen::VectorXd xf = randn(n, 1);
  // A cost whose unconstrained minimum lies well away from xf.
  const Eigen::VectorXd x_unc = xf + randn(n, 1) * 3.0;
  p.g = -p.H * x_unc;

  if (spec.n_eq > 0) {
    p.A_eq = randn(spec.n_eq, n);
    if (spec.degenerate && spec.n_eq >= 3 && unit(rng) < 0.3) {
      p.A_eq.row(spec.n_eq - 1) = 0.7 * p.A_eq.row(0) - 1.3 * p.A_eq.row(1);  // redundant, consistent
    }
    p.b_eq = p.A_eq * xf;
  }

  auto margin = [&]() { return unit(rng) < 0.2 ? 0.0 : unit(rng); };
  for (int i = 0; i < spec.n_ineq; ++i) {
    const double type = unit(rng);
    if (spec.degenerate && i > 0 && type > 0.9) {
      const int j = static_cast<int>(unit(rng) * i);
      const double alpha = (unit(rng) < 0.5 ? -1.0 : 1.0) * (0.5 + unit(rng));
      p.C.row(i) = alpha * p.C.row(j);
    } else {
      p.C.row(i) = randn(1, n) * std::pow(10.0, -1.0 + 2.0 * unit(rng));
    }
    const double cx = p.C.row(i).dot(xf);
    if (type < 0.3 || type > 0.9) {
      p.lower(i) = cx - margin();
      p.upper(i) = cx + margin();
    } else if (type < 0.5) {
      p.lower(i) = cx - margin();
    } else if (type < 0.7) {
      p.upper(i) = cx + margin();
    } else if (type < 0.8 || !spec.degenerate) {
      // both sides infinite
    } else {
      p.lower(i) = cx;
      p.upper(i) = cx;
    }
  }
  if (spec.bounds) {
    for (int i = 0; i < n; ++i) {
      const double type = unit(rng);
      if (type < 0.25) {
        p.lb(i) = xf(i) - margin();
      } else if (type < 0.5) {
        p.ub(i) = xf(i) + margin();
      } else if (type < 0.7) {
        p.lb(i) = xf(i) - margin();
        p.ub(i) = xf(i) + margin();
      } else if (spec.degenerate && type < 0.75) {
        p.lb(i) = xf(i);
        p.ub(i) = xf(i);
      }
    }
  }
  if (feasible_point != nullptr) *feasible_point = xf;
  return p;
}

KktResiduals kktResiduals(const QpProblem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda_eq,
                           const Eigen::VectorXd& lambda_ineq, const Eigen::VectorXd& lambda_bound) {
  KktResiduals res;
  const Eigen::MatrixXd H = p.H.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd hx = H * x;
  const Eigen::VectorXd stat =
      hx + p.g - p.A_eq.transpose() * lambda_eq - p.C.transpose() * lambda_ineq - lambda_bound;
  res.stationarity =
      stat.lpNorm<Eigen::Infinity>() / (1.0 + p.g.lpNorm<Eigen::Infinity>() + hx.lpNorm<Eigen::Infinity>());

  auto check_side = [&res](double value, double lo, double hi, double lambda) {
    res.primal = std::max({res.primal, lo - value, value - hi});
    if (lo == hi) return;  // equality: multiplier of either sign
    if (lambda > 0.0) {
      if (lo == -kInf) {
        res.dual = std::max(res.dual, lambda);
      } else {
        res.complementarity = std::max(res.complementarity, lambda * std::abs(value - lo));
      }
    } else if (lambda < 0.0) {
      if (hi == kInf) {
        res.dual = std::max(res.dual, -lambda);
      } else {
        res.complementarity = std::max(res.complementarity, -lambda * std::abs(hi - value));
      }
    }
  };
  if (p.numEqualities() > 0) {
    res.primal = std::max(res.primal, (p.A_eq * x - p.b_eq).lpNorm<Eigen::Infinity>());
  }
  if (p.numInequalities() > 0) {
    const Eigen::VectorXd cx = p.C * x;
    for (int i = 0; i < p.numInequalities(); ++i) check_side(cx(i), p.lower(i), p.upper(i), lambda_ineq(i));
  }
  for (int i = 0; i < p.numVariables(); ++i) check_side(x(i), p.lb(i), p.ub(i), lambda_bound(i));
  return res;
}

double qpCost(const QpProblem& p, const Eigen::VectorXd& x) {
  const Eigen::MatrixXd H = p.H.selfadjointView<Eigen::Lower>();
  return 0.5 * x.dot(H * x) + p.g.dot(x);
}

std::optional<Eigen::VectorXd> bruteForceSolve(const QpProblem& p, double tol) {
  const int n = p.numVariables();
  const Eigen::MatrixXd H = p.H.selfadjointView<Eigen::Lower>();
  // Candidate normals nᵀx ≥ b (inequality) or nᵀx = b (equality).
  struct Candidate {
    Eigen::VectorXd normal;
    double rhs;
    bool equality;
  };
  std::vector<std::vector<Candidate>> choices;  // per constraint: the possible active states
  std::vector<Candidate> always;
  for (int i = 0; i < p.numEqualities(); ++i) always.push_back({p.A_eq.row(i).transpose(), p.b_eq(i), true});
  auto add_two_sided = [&](const Eigen::VectorXd& row, double lo, double hi) {
    if (lo == hi) {
      always.push_back({row, lo, true});
      return;
    }
    std::vector<Candidate> c;
    c.push_back({Eigen::VectorXd(), 0.0, false});  // inactive (empty normal)
    if (std::isfinite(lo)) c.push_back({row, lo, false});
    if (std::isfinite(hi)) c.push_back({-row, -hi, false});
    if (c.size() > 1) choices.push_back(c);
  };
  for (int i = 0; i < p.numInequalities(); ++i)
    add_two_sided(p.C.row(i).transpose(), p.lower(i), p.upper(i));
  for (int i = 0; i < n; ++i) add_two_sided(Eigen::VectorXd::Unit(n, i), p.lb(i), p.ub(i));

  auto feasible = [&](const Eigen::VectorXd& x) {
    if (p.numEqualities() > 0 && (p.A_eq * x - p.b_eq).lpNorm<Eigen::Infinity>() > tol) return false;
    for (int i = 0; i < p.numInequalities(); ++i) {
      const double v = p.C.row(i).dot(x);
      if (v < p.lower(i) - tol || v > p.upper(i) + tol) return false;
    }
    for (int i = 0; i < n; ++i) {
      if (x(i) < p.lb(i) - tol || x(i) > p.ub(i) + tol) return false;
    }
    return true;
  };

  std::optional<Eigen::VectorXd> best;
  double best_cost = kInf;
  std::vector<int> pick(choices.size(), 0);
  std::vector<const Candidate*> active;
  std::function<void(std::size_t)> recurse = [&](std::size_t level) {
    if (level == choices.size()) {
      active.clear();
      for (const Candidate& c : always) active.push_back(&c);
      for (std::size_t k = 0; k < choices.size(); ++k) {
        if (pick[k] != 0) active.push_back(&choices[k][static_cast<std::size_t>(pick[k])]);
      }
      const int q = static_cast<int>(active.size());
      if (q > n) return;
      // [H N; Nᵀ 0][x; -u] = [-g; b]
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + q, n + q);
      Eigen::VectorXd rhs(n + q);
      K.topLeftCorner(n, n) = H;
      rhs.head(n) = -p.g;
      for (int j = 0; j < q; ++j) {
        K.block(0, n + j, n, 1) = active[static_cast<std::size_t>(j)]->normal;
        K.block(n + j, 0, 1, n) = active[static_cast<std::size_t>(j)]->normal.transpose();
        rhs(n + j) = active[static_cast<std::size_t>(j)]->rhs;
      }
      Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
      if (lu.rank() < n + q) return;
      const Eigen::VectorXd sol = lu.solve(rhs);
      const Eigen::VectorXd x = sol.head(n);
      for (int j = 0; j < q; ++j) {
        if (!active[static_cast<std::size_t>(j)]->equality && -sol(n + j) < -tol) return;
      }
      if (!feasible(x)) return;
      const double cost = qpCost(p, x);
      if (cost < best_cost) {
        best_cost = cost;
        best = x;
      }
      return;
    }
    for (std::size_t c = 0; c < choices[level].size(); ++c) {
      pick[level] = static_cast<int>(c);
      recurse(level + 1);
    }
  };
  recurse(0);
  return best;
}

}  // namespace toro::qp::test
