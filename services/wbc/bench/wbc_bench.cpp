// wbc_bench: the wrench distribution QP eq. (6) + eq. (22) and the whole controller step on the real robot.
//
//   QpSolve/<family>/{cold,warm}  solve time of the controller's own QP problems (18 variables, 59 rows),
//                                 recorded from 200 consecutive controller steps with a moving command
//                                 (so the warm start sees tick-to-tick changes) and replayed in order.
//   Step/<family>                 WholeBodyController::step: model (FK, CRBA, Coriolis, CoM coordinates),
//                                 impedance, QP build + warm solve, torques eq. (7).
// Families: double_support (standing posture, config stand) and four_contacts (wall posture of
// common/posture/scenarios/wall.yaml, config wall, a push command toward the feet).
// Run: <build>/bin/wbc_bench   (not part of ctest)
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "wbc_test_support.hpp"

namespace {

using namespace toro;
using namespace toro::wbc;

constexpr int kSequence = 200;

struct Family {
  WbcConfig config;
  Eigen::VectorXd q;
  bool hands;
};

Family family(bool four_contacts) {
  return four_contacts ? Family{test::scenarioConfig("wall"), test::wallConfiguration(), true}
                       : Family{test::scenarioConfig("stand"), test::standingConfiguration(), false};
}

// Tick k of a smooth motion command around the rest input.
void command(const WbcInput& rest, int k, bool push, WbcInput& in) {
  const double ph = 2.0 * M_PI * k / kSequence;
  in.com_position_cmd =
      rest.com_position_cmd + Eigen::Vector3d(0.01 * std::sin(ph), 0.005 * std::cos(ph), 0.0);
  in.com_velocity_cmd = Eigen::Vector3d(0.05 * std::cos(ph), 0.0, 0.0);
  in.com_acceleration_cmd = Eigen::Vector3d(push ? -2.0 - 2.0 * std::sin(ph) : 0.3 * std::sin(ph), 0.0, 0.0);
  in.com_impedance_mask = {!push, true, true};
  in.v.setZero();
  in.v[6] = 0.05 * std::sin(3 * ph);
}

std::vector<qp::QpProblem> recordProblems(bool four_contacts) {
  const Family f = family(four_contacts);
  const model::Model& m = test::toroModel();
  WholeBodyController wbc(m, f.config);
  const WbcInput rest = test::restInput(m, f.q, f.hands);
  WbcInput in = rest;
  WbcOutput out(m);
  std::vector<qp::QpProblem> seq;
  for (int k = 0; k < kSequence; ++k) {
    command(rest, k, four_contacts, in);
    wbc.step(in, out);
    seq.push_back(wbc.qpProblem());
  }
  return seq;
}

void BM_QpSolve(benchmark::State& state, bool four_contacts, bool warm) {
  const std::vector<qp::QpProblem> seq = recordProblems(four_contacts);
  const qp::QpProblem& p0 = seq.front();
  qp::QpSolver solver(p0.numVariables(), p0.numEqualities(), p0.numInequalities());
  solver.settings().max_iterations = 200;
  std::size_t k = 0;
  long iterations = 0, solves = 0, failures = 0;
  for (auto _ : state) {
    const qp::QpStatus st = warm ? solver.solveWarm(seq[k]) : solver.solve(seq[k]);
    benchmark::DoNotOptimize(st);
    iterations += solver.iterations();
    failures += st != qp::QpStatus::kOptimal;
    ++solves;
    k = (k + 1) % seq.size();
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(solves);
  state.counters["non_optimal"] = static_cast<double>(failures);
}

void BM_Step(benchmark::State& state, bool four_contacts) {
  const Family f = family(four_contacts);
  const model::Model& m = test::toroModel();
  WholeBodyController wbc(m, f.config);
  const WbcInput rest = test::restInput(m, f.q, f.hands);
  std::vector<WbcInput> inputs(kSequence, rest);
  for (int k = 0; k < kSequence; ++k) command(rest, k, four_contacts, inputs[static_cast<std::size_t>(k)]);
  WbcOutput out(m);
  std::size_t k = 0;
  long not_ok = 0;
  double qp_us = 0.0;
  long steps = 0;
  for (auto _ : state) {
    const WbcStepStatus st = wbc.step(inputs[k], out);
    benchmark::DoNotOptimize(st);
    not_ok += st != WbcStepStatus::kOk;
    qp_us += out.qp_solve_time_us;
    ++steps;
    k = (k + 1) % inputs.size();
  }
  state.counters["not_ok"] = static_cast<double>(not_ok);
  state.counters["qp_us"] = qp_us / static_cast<double>(steps);
}

BENCHMARK_CAPTURE(BM_QpSolve, double_support / cold, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_QpSolve, double_support / warm, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_QpSolve, four_contacts / cold, true, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_QpSolve, four_contacts / warm, true, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Step, double_support, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Step, four_contacts, true)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
