// Timing of the toro_model functions on toro.urdf (Google Benchmark; not run by ctest).
//   model_bench [--benchmark_filter=...]   (URDF path: $TORO_URDF or the source tree's toro.urdf)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>
#include <random>

#include "toro/model/model.hpp"

namespace {

using namespace toro::model;

struct Fixture {
  Model model;
  Data data;
  Eigen::VectorXd q, v, a, tau;
  std::vector<int> contact_frames;
  Eigen::MatrixXd J;
  explicit Fixture(Model m) : model(std::move(m)), data(model) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    q = neutral(model);
    for (int j = 0; j < model.njoints; ++j) q(model.jointIdxQ(j)) = 0.3 * u(rng);
    q.segment<4>(3) = Eigen::Vector4d(0.1, -0.2, 0.05, 1.0).normalized();
    q.head<3>() << 0.1, 0.0, 1.0;
    v = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return u(rng); });
    a = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return u(rng); });
    tau = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 10 * u(rng); });
    for (const char* f : {"r_sole", "l_sole", "r_hand_contact", "l_hand_contact"}) {
      const int id = model.findFrame(f);
      contact_frames.push_back(id >= 0 ? id : static_cast<int>(model.frames.size()) - 1);
    }
    J.resize(6, model.nv);
    forwardKinematics(model, data, q, v);
  }
};

Fixture& fixture() {
  static Fixture f([] {
    const char* env = std::getenv("TORO_URDF");
    const std::string path = env ? env : std::string(TORO_SOURCE_DIR_FOR_BENCH) + "/common/robot/toro.urdf";
    return loadModelFromUrdfFile(path);
  }());
  return f;
}

// One timed call: `prepare` (may be null) sets up what `call` reads, after the forward kinematics of
// (q, v); only `call` is timed.
struct TimedCall {
  const char* name;
  void (*prepare)(Fixture&);
  void (*call)(Fixture&);
};

void prepareDynamics(Fixture& f) {
  crba(f.model, f.data);
  nonLinearEffects(f.model, f.data);
}

const TimedCall kTimedCalls[] = {
    {"BM_ForwardKinematicsQ", nullptr, [](Fixture& f) { forwardKinematics(f.model, f.data, f.q); }},
    {"BM_ForwardKinematicsQV", nullptr, [](Fixture& f) { forwardKinematics(f.model, f.data, f.q, f.v); }},
    {"BM_FrameJacobian", nullptr,
     [](Fixture& f) {
       frameJacobian(f.model, f.data, f.contact_frames[0], f.J);
       benchmark::DoNotOptimize(f.J.data());
     }},
    {"BM_FrameJdotV", nullptr,
     [](Fixture& f) {
       benchmark::DoNotOptimize(frameClassicalAccelerationBias(f.model, f.data, f.contact_frames[0]));
     }},
    {"BM_CenterOfMassJacobian", nullptr, [](Fixture& f) { centerOfMassJacobian(f.model, f.data); }},
    {"BM_Crba", nullptr, [](Fixture& f) { crba(f.model, f.data); }},
    {"BM_NonLinearEffects", nullptr, [](Fixture& f) { nonLinearEffects(f.model, f.data); }},
    {"BM_Rnea", nullptr, [](Fixture& f) { rnea(f.model, f.data, f.a); }},
    {"BM_GeneralizedGravity", nullptr, [](Fixture& f) { computeGeneralizedGravity(f.model, f.data); }},
    {"BM_CoriolisMatrix", nullptr, [](Fixture& f) { computeCoriolisMatrix(f.model, f.data); }},
    {"BM_CentroidalMap", nullptr, [](Fixture& f) { computeCentroidalMap(f.model, f.data); }},
    {"BM_CentroidalMapTimeVariation", nullptr,
     [](Fixture& f) { computeCentroidalMapTimeVariation(f.model, f.data); }},
    {"BM_ForwardDynamicsCholesky", prepareDynamics,
     [](Fixture& f) { forwardDynamics(f.model, f.data, f.tau); }},
    {"BM_CentroidalCoordinates",
     [](Fixture& f) {
       prepareDynamics(f);
       computeGeneralizedGravity(f.model, f.data);
       computeCoriolisMatrix(f.model, f.data);
       centerOfMassJacobian(f.model, f.data);
     },
     [](Fixture& f) { computeCentroidalCoordinates(f.model, f.data); }},
};

void timeCall(benchmark::State& st, const TimedCall& timed) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  if (timed.prepare) timed.prepare(f);
  for (auto _ : st) timed.call(f);
}

// What the controller needs every 1 kHz tick; with_centroidal_coordinates: plus what the paper's
// CoM-coordinate controller adds (g, C, T, Mc, Cc).
void fullControlTick(benchmark::State& st, bool with_centroidal_coordinates) {
  auto& f = fixture();
  Vector6d sink = Vector6d::Zero();
  for (auto _ : st) {
    forwardKinematics(f.model, f.data, f.q, f.v);
    for (int fr : f.contact_frames) {
      frameJacobian(f.model, f.data, fr, f.J);
      sink += frameClassicalAccelerationBias(f.model, f.data, fr);
      benchmark::DoNotOptimize(f.J.data());
    }
    crba(f.model, f.data);
    nonLinearEffects(f.model, f.data);
    if (with_centroidal_coordinates) {
      computeGeneralizedGravity(f.model, f.data);
      computeCoriolisMatrix(f.model, f.data);
    }
    centerOfMassJacobian(f.model, f.data);
    computeCentroidalMap(f.model, f.data);
    computeCentroidalMapTimeVariation(f.model, f.data);
    if (with_centroidal_coordinates) computeCentroidalCoordinates(f.model, f.data);
    benchmark::DoNotOptimize(sink);
  }
}

// Registered at start-up in this order (the names are those the timings have always been reported under).
const bool kRegistered = [] {
  for (const TimedCall& timed : kTimedCalls)
    benchmark::RegisterBenchmark(timed.name, [&timed](benchmark::State& st) { timeCall(st, timed); });
  benchmark::RegisterBenchmark("BM_FullControlTick",
                               [](benchmark::State& st) { fullControlTick(st, false); });
  benchmark::RegisterBenchmark("BM_FullControlTickWithCentroidalCoordinates",
                               [](benchmark::State& st) { fullControlTick(st, true); });
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
