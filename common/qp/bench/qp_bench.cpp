// qp_bench: toro_qp on problems shaped like the controller's, cold and warm started.
//
//   double_support  wrench distribution QP eq. (6) over two feet: 12 variables (two 6-D sole wrenches),
//                   cost ‖Gw − w_des‖²_W + ε‖w‖², friction pyramid + CoP + yaw torque rows per foot,
//                   unilateral normal force as bounds, torque rows eq. (22) for the 12 leg joints.
//   four_contacts   the same with both hands on the wall as 3-D point forces (18 variables), friction
//                   pyramid and 0 ≤ f⊥ ≤ 1000 N, torque rows eq. (22) for all 27 joints (the 2 neck rows
//                   carry no contact term and are zero rows).
//   cam_optimizer   motion optimizer QP eq. (8)-(10), eq. (19): 16 velocities (waist yaw, 12 arm joints,
//                   3 torso
//                   angular rates), 3 CAM equality rows, joint velocity bounds. Its H (the weights) is
//                   constant, so every solve after the first reuses the cached Cholesky factor; the
//                   two wrench QPs get a new H every tick (the CoM moves).
//
// Each family is a periodic sequence of 1000 problems (one per 1 ms tick of a smooth 1 s motion); the
// benchmark cycles through it, solving every problem cold or warm-started from the previous one.
// Jacobian-transpose rows come from TORO's zero-pose joint table (shared/robot) bent into a wall-push
// posture with a fixed pseudo-random perturbation: realistic magnitudes and sparsity, not exact
// kinematics. Counters: iterations and active constraints per solve.
#include "toro/qp/qp_solver.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

using toro::qp::QpProblem;
using toro::qp::QpSolver;
using toro::qp::QpStatus;

constexpr double kMass = 79.2;
constexpr double kGravity = 9.81;
constexpr double kMu = 0.6;
constexpr double kHalfLength = 0.095;  // sole 0.19 x 0.10 m
constexpr double kHalfWidth = 0.05;
constexpr double kYawFriction = 0.02;  // |τz| ≤ γ fz
constexpr double kHandMaxForce = 1000.0;
constexpr int kTicks = 1000;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

struct Joint {
  Eigen::Vector3d position;  // world
  Eigen::Vector3d axis;      // world, unit
  double max_torque;
};

// A fixed, reproducible posture: joints of TORO's table moved into a crouched wall-push pose.
struct Posture {
  std::array<Eigen::Vector3d, 2> feet{Eigen::Vector3d(0.0, -0.113, 0.0), Eigen::Vector3d(0.0, 0.113, 0.0)};
  std::array<Eigen::Vector3d, 2> hands{Eigen::Vector3d(0.9, -0.3, 1.0), Eigen::Vector3d(0.9, 0.3, 1.0)};
  Eigen::Vector3d com{0.251, 0.0, 0.79};
  std::array<std::array<Joint, 6>, 2> legs;
  Joint waist;
  std::array<std::array<Joint, 6>, 2> arms;

  Posture() {
    std::mt19937_64 rng(42);
    std::normal_distribution<double> gauss(0.0, 1.0);
    auto perturb_axis = [&](Eigen::Vector3d a) {
      a += 0.25 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      return a.normalized();
    };
    const std::array<double, 6> leg_tau{176, 100, 100, 165, 50, 165};
    const std::array<Eigen::Vector3d, 6> leg_axes{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                                  Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                                                  Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
    // Heights above the sole of hip roll, hip pitch/yaw, knee, ankle roll, ankle pitch; the knee is
    // bent forward and the pelvis sits behind the feet as in the wall scenario.
    const std::array<double, 6> leg_z{0.94, 0.82, 0.82, 0.42, 0.02, 0.0};
    const std::array<double, 6> leg_x{0.08, 0.08, 0.08, 0.22, 0.0, 0.0};
    for (int s = 0; s < 2; ++s) {
      const double y = s == 0 ? -1.0 : 1.0;
      for (int j = 0; j < 6; ++j) {
        legs[s][j] = {Eigen::Vector3d(leg_x[j], y * (j == 0 ? 0.1 : 0.125), leg_z[j]),
                      perturb_axis(leg_axes[j]), 0.75 * leg_tau[j]};
      }
    }
    waist = {Eigen::Vector3d(0.15, 0.0, 1.07), Eigen::Vector3d(0.3, 0.0, 1.0).normalized(), 0.75 * 100.0};
    const std::array<double, 6> arm_tau{100, 100, 40, 40, 40, 35};
    const std::array<double, 6> along{0.0, 0.05, 0.1, 0.5, 0.85, 0.92};
    for (int s = 0; s < 2; ++s) {
      const double y = s == 0 ? -1.0 : 1.0;
      const Eigen::Vector3d shoulder(0.33, y * 0.26, 1.40);
      const std::array<Eigen::Vector3d, 6> arm_axes{Eigen::Vector3d(0.0, -0.866 * y, 0.5 * y),
                                                    Eigen::Vector3d(-y, 0.0, 0.0),
                                                    Eigen::Vector3d(0.0, 0.0, -y),
                                                    Eigen::Vector3d(0.0, -1.0, 0.0),
                                                    Eigen::Vector3d(0.0, 0.0, -y),
                                                    Eigen::Vector3d(-y, 0.0, 0.0)};
      for (int j = 0; j < 6; ++j) {
        // Elbow bent 0.12 m below the shoulder-hand line.
        const double bend = 0.12 * std::sin(M_PI * along[j]);
        arms[s][j] = {shoulder + along[j] * (hands[s] - shoulder) - Eigen::Vector3d(0.0, 0.0, bend),
                      perturb_axis(arm_axes[j]), 0.75 * arm_tau[j]};
      }
    }
  }
};

// Torque the joint feels from a wrench (force f, moment τ) applied at point p: aᵀ((p − o) × f + τ),
// i.e. the row [(a × (p − o))ᵀ, aᵀ] of the contact Jacobian transpose.
Eigen::Matrix<double, 1, 6> jtRow(const Joint& j, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 1, 6> row;
  row.head<3>() = j.axis.cross(p - j.position).transpose();
  row.tail<3>() = j.axis.transpose();
  return row;
}

// The CoM drifts by ±1 cm along the period, so the wrench map G, and with it H, changes every tick
// (as in the controller) and no solve can reuse the previous Cholesky factor.
Eigen::Vector3d comAt(const Eigen::Vector3d& com, int tick) {
  const double ph = 2.0 * M_PI * tick / kTicks;
  return com + Eigen::Vector3d(0.01 * std::sin(ph), 0.0, 0.005 * std::cos(ph));
}

// Smooth periodic CoM wrench reference over one period of kTicks ticks: force = m·(a + g) with a
// sagittal acceleration of amplitude accel_x (offset push_x), moments of amplitude moment (Nm).
Eigen::Matrix<double, 6, 1> desiredWrench(int tick, double push_x, double accel_x, double moment) {
  const double ph = 2.0 * M_PI * tick / kTicks;
  Eigen::Matrix<double, 6, 1> w;
  w << kMass * (push_x + accel_x * std::sin(ph)), kMass * 0.5 * std::sin(3 * ph),
      kMass * (kGravity + 2.0 * std::sin(2 * ph)), 0.6 * moment * std::sin(2 * ph), moment * std::sin(ph),
      0.2 * moment * std::cos(ph);
  return w;
}

// Friction pyramid, CoP and yaw-torque rows of one sole wrench (f, τ) at columns c..c+5:
// |fx|, |fy| ≤ μ fz; |τy| ≤ X fz, |τx| ≤ Y fz; |τz| ≤ γ fz. fz ≥ 0 is a bound.
int addFootRows(QpProblem& p, int row, int c) {
  const std::array<std::pair<int, double>, 5> limited{
      {{0, kMu}, {1, kMu}, {4, kHalfLength}, {3, kHalfWidth}, {5, kYawFriction}}};
  for (const auto& [component, coefficient] : limited) {
    for (double sign : {1.0, -1.0}) {
      p.C(row, c + component) = sign;
      p.C(row, c + 2) = -coefficient;
      p.upper(row) = 0.0;
      ++row;
    }
  }
  p.lb(c + 2) = 0.0;
  return row;
}

// Point contact on the wall (normal −x on the robot): fn = −fx ∈ [0, f_max], |fy|, |fz| ≤ μ fn.
int addHandRows(QpProblem& p, int row, int c) {
  for (int component : {1, 2}) {
    for (double sign : {1.0, -1.0}) {
      p.C(row, c + component) = sign;
      p.C(row, c) = kMu;  // sign·f_t − μ(−fx) ≤ 0
      p.upper(row) = 0.0;
      ++row;
    }
  }
  p.lb(c) = -kHandMaxForce;
  p.ub(c) = 0.0;
  return row;
}

// Torque rows eq. (22): −τ̄ − τff ≤ −J'ᵀw ≤ τ̄ − τff, with a smooth bias torque τff.
void setTorqueRow(QpProblem& p, int row, double max_torque, double tau_ff) {
  p.lower(row) = -max_torque - tau_ff;
  p.upper(row) = max_torque - tau_ff;
}

void setCost(QpProblem& p, const Eigen::MatrixXd& G, const Eigen::Matrix<double, 6, 1>& w_des) {
  Eigen::Matrix<double, 6, 1> weights;
  weights << 1.0, 1.0, 1.0, 10.0, 10.0, 10.0;  // angular part weighted higher, as in the paper
  const double eps = 1e-4;
  p.H = G.transpose() * weights.asDiagonal() * G + eps * Eigen::MatrixXd::Identity(G.cols(), G.cols());
  p.g = -G.transpose() * weights.asDiagonal() * w_des;
}

std::vector<QpProblem> doubleSupportSequence() {
  Posture pose;
  pose.com = Eigen::Vector3d(0.03, 0.0, 0.85);  // rising phase: CoM above the feet
  const int n = 12, n_ineq = 20 + 12;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(6, n);
  std::vector<QpProblem> seq;
  for (int t = 0; t < kTicks; ++t) {
    for (int s = 0; s < 2; ++s) {
      G.block<3, 3>(0, 6 * s).setIdentity();
      G.block<3, 3>(3, 6 * s) = skew(pose.feet[s] - comAt(pose.com, t));
      G.block<3, 3>(3, 6 * s + 3).setIdentity();
    }
    QpProblem p(n, 0, n_ineq);
    setCost(p, G, desiredWrench(t, 0.0, 3.0, 50.0));  // rising phase
    int row = addFootRows(p, 0, 0);
    row = addFootRows(p, row, 6);
    for (int s = 0; s < 2; ++s) {
      for (int j = 0; j < 6; ++j) {
        const Joint& joint = pose.legs[s][j];
        p.C.block<1, 6>(row, 6 * s) = -jtRow(joint, pose.feet[s]);
        setTorqueRow(p, row, joint.max_torque, 0.4 * joint.max_torque * std::sin(2 * M_PI * t / kTicks + j));
        ++row;
      }
    }
    seq.push_back(p);
  }
  return seq;
}

std::vector<QpProblem> fourContactsSequence() {
  const Posture pose;
  const int n = 18, n_ineq = 20 + 8 + 27;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(6, n);
  std::vector<QpProblem> seq;
  for (int t = 0; t < kTicks; ++t) {
    const Eigen::Vector3d com = comAt(pose.com, t);
    for (int s = 0; s < 2; ++s) {
      G.block<3, 3>(0, 6 * s).setIdentity();
      G.block<3, 3>(3, 6 * s) = skew(pose.feet[s] - com);
      G.block<3, 3>(3, 6 * s + 3).setIdentity();
      G.block<3, 3>(0, 12 + 3 * s).setIdentity();
      G.block<3, 3>(3, 12 + 3 * s) = skew(pose.hands[s] - com);
    }
    QpProblem p(n, 0, n_ineq);
    setCost(p, G, desiredWrench(t, -4.5, 1.0, 30.0));  // push phase: −sign(x_c0)·K, K = 5 m/s²
    int row = addFootRows(p, 0, 0);
    row = addFootRows(p, row, 6);
    row = addHandRows(p, row, 12);
    row = addHandRows(p, row, 15);
    const double ph = 2 * M_PI * t / kTicks;
    for (int s = 0; s < 2; ++s) {
      for (int j = 0; j < 6; ++j) {
        const Joint& joint = pose.legs[s][j];
        p.C.block<1, 6>(row, 6 * s) = -jtRow(joint, pose.feet[s]);
        setTorqueRow(p, row++, joint.max_torque, 0.4 * joint.max_torque * std::sin(ph + j));
      }
    }
    for (int s = 0; s < 2; ++s) {  // waist is upstream of both arms
      p.C.block<1, 3>(row, 12 + 3 * s) = -jtRow(pose.waist, pose.hands[s]).head<3>();
    }
    setTorqueRow(p, row++, pose.waist.max_torque, 5.0 * std::sin(ph));
    for (int s = 0; s < 2; ++s) {
      for (int j = 0; j < 6; ++j) {
        const Joint& joint = pose.arms[s][j];
        p.C.block<1, 3>(row, 12 + 3 * s) = -jtRow(joint, pose.hands[s]).head<3>();
        setTorqueRow(p, row++, joint.max_torque, 0.4 * joint.max_torque * std::cos(ph + j));
      }
    }
    for (int j = 0; j < 2; ++j) setTorqueRow(p, row++, 0.75 * 8.4, 0.5 * std::sin(ph));  // neck: zero rows
    seq.push_back(p);
  }
  return seq;
}

std::vector<QpProblem> camSequence() {
  const int n = 16, n_eq = 3;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  // Rotational centroidal map of the adjusted DoFs (kg m²): arms dominate, torso rates are large.
  Eigen::MatrixXd A(3, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 3; ++i) A(i, j) = (j >= 13 ? 2.0 : 0.4) * gauss(rng);
  Eigen::VectorXd v_max(n), weight(n), xd_amp(n);
  v_max(0) = 1.9;                                                         // waist yaw
  for (int j = 1; j <= 12; ++j) v_max(j) = (j - 1) % 6 < 2 ? 1.9 : 2.74;  // arms
  for (int j = 13; j < 16; ++j) v_max(j) = 1.0;                           // torso angular rate
  for (int j = 0; j < n; ++j) {
    weight(j) = j >= 13 ? 10.0 : 1.0 + 0.2 * j;
    xd_amp(j) = 0.4 * gauss(rng);
  }
  std::vector<QpProblem> seq;
  for (int t = 0; t < kTicks; ++t) {
    const double ph = 2 * M_PI * t / kTicks;
    QpProblem p(n, n_eq, 0);
    p.H = weight.asDiagonal();
    for (int j = 0; j < n; ++j) p.g(j) = -weight(j) * xd_amp(j) * std::sin(ph + 0.3 * j);  // eq. (10)
    p.A_eq = A;
    // eq. (9)/eq. (19): l_ref − Ā_u ẋ_u, large enough in y to saturate some joints.
    p.b_eq << 1.0 * std::sin(ph), 7.0 * std::sin(ph) + 1.5, 0.5 * std::cos(2 * ph);
    p.lb = -v_max;
    p.ub = v_max;
    seq.push_back(p);
  }
  return seq;
}

void runSequence(benchmark::State& state, const std::vector<QpProblem>& seq, bool warm) {
  const QpProblem& first = seq.front();
  QpSolver solver(first.numVariables(), first.numEqualities(), first.numInequalities());
  if (solver.solve(first) != QpStatus::kOptimal) {
    state.SkipWithError(solver.statusMessage().c_str());
    return;
  }
  std::size_t k = 1;
  long iterations = 0, active = 0, solves = 0, max_iterations = 0;
  for (auto _ : state) {
    const QpProblem& p = seq[k];
    k = k + 1 == seq.size() ? 0 : k + 1;
    const QpStatus status = warm ? solver.solveWarm(p) : solver.solve(p);
    if (status != QpStatus::kOptimal) {
      state.SkipWithError(solver.statusMessage().c_str());
      break;
    }
    iterations += solver.iterations();
    max_iterations = std::max<long>(max_iterations, solver.iterations());
    active += static_cast<long>(solver.activeSet().size());
    ++solves;
  }
  if (solves > 0) {
    state.counters["iters"] = static_cast<double>(iterations) / static_cast<double>(solves);
    state.counters["max_iters"] = static_cast<double>(max_iterations);
    state.counters["active"] = static_cast<double>(active) / static_cast<double>(solves);
  }
}

// The sequences, built once.
const std::vector<QpProblem>& doubleSupport() {
  static const std::vector<QpProblem> kSeq = doubleSupportSequence();
  return kSeq;
}
const std::vector<QpProblem>& fourContacts() {
  static const std::vector<QpProblem> kSeq = fourContactsSequence();
  return kSeq;
}
const std::vector<QpProblem>& cam() {
  static const std::vector<QpProblem> kSeq = camSequence();
  return kSeq;
}

// Each sequence solved cold (solve) and warm (solveWarm), registered in this order under these names.
struct TimedSequence {
  const char* name;
  const std::vector<QpProblem>& (*sequence)();
};
const TimedSequence kSequences[] = {
    {"bmDoubleSupport", doubleSupport}, {"bmFourContacts", fourContacts}, {"bmCamOptimizer", cam}};

const bool kRegistered = [] {
  for (const TimedSequence& t : kSequences) {
    for (const bool warm : {false, true}) {
      const std::string name = std::string(t.name) + (warm ? "Warm" : "Cold");
      benchmark::RegisterBenchmark(name.c_str(), [&t, warm](benchmark::State& s) {
        runSequence(s, t.sequence(), warm);
      })->Unit(benchmark::kMicrosecond);
    }
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
