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

void BM_ForwardKinematicsQ(benchmark::State& st) {
  auto& f = fixture();
  for (auto _ : st) forwardKinematics(f.model, f.data, f.q);
}
void BM_ForwardKinematicsQV(benchmark::State& st) {
  auto& f = fixture();
  for (auto _ : st) forwardKinematics(f.model, f.data, f.q, f.v);
}
void BM_FrameJacobian(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) {
    frameJacobian(f.model, f.data, f.contact_frames[0], f.J);
    benchmark::DoNotOptimize(f.J.data());
  }
}
void BM_FrameJdotV(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st)
    benchmark::DoNotOptimize(frameClassicalAccelerationBias(f.model, f.data, f.contact_frames[0]));
}
void BM_CenterOfMassJacobian(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) centerOfMassJacobian(f.model, f.data);
}
void BM_Crba(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) crba(f.model, f.data);
}
void BM_NonLinearEffects(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) nonLinearEffects(f.model, f.data);
}
void BM_Rnea(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) rnea(f.model, f.data, f.a);
}
void BM_GeneralizedGravity(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) computeGeneralizedGravity(f.model, f.data);
}
void BM_CoriolisMatrix(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) computeCoriolisMatrix(f.model, f.data);
}
void BM_CentroidalMap(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) computeCentroidalMap(f.model, f.data);
}
void BM_CentroidalMapTimeVariation(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  for (auto _ : st) computeCentroidalMapTimeVariation(f.model, f.data);
}
void BM_ForwardDynamicsCholesky(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  crba(f.model, f.data);
  nonLinearEffects(f.model, f.data);
  for (auto _ : st) forwardDynamics(f.model, f.data, f.tau);
}
void BM_CentroidalCoordinates(benchmark::State& st) {
  auto& f = fixture();
  forwardKinematics(f.model, f.data, f.q, f.v);
  crba(f.model, f.data);
  nonLinearEffects(f.model, f.data);
  computeGeneralizedGravity(f.model, f.data);
  computeCoriolisMatrix(f.model, f.data);
  centerOfMassJacobian(f.model, f.data);
  for (auto _ : st) computeCentroidalCoordinates(f.model, f.data);
}

// What the controller needs every 1 kHz tick.
void BM_FullControlTick(benchmark::State& st) {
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
    centerOfMassJacobian(f.model, f.data);
    computeCentroidalMap(f.model, f.data);
    computeCentroidalMapTimeVariation(f.model, f.data);
    benchmark::DoNotOptimize(sink);
  }
}
// The full tick plus what the paper's CoM-coordinate controller adds (g, C, T, Mc, Cc).
void BM_FullControlTickWithCentroidalCoordinates(benchmark::State& st) {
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
    computeGeneralizedGravity(f.model, f.data);
    computeCoriolisMatrix(f.model, f.data);
    centerOfMassJacobian(f.model, f.data);
    computeCentroidalMap(f.model, f.data);
    computeCentroidalMapTimeVariation(f.model, f.data);
    computeCentroidalCoordinates(f.model, f.data);
    benchmark::DoNotOptimize(sink);
  }
}

BENCHMARK(BM_ForwardKinematicsQ);
BENCHMARK(BM_ForwardKinematicsQV);
BENCHMARK(BM_FrameJacobian);
BENCHMARK(BM_FrameJdotV);
BENCHMARK(BM_CenterOfMassJacobian);
BENCHMARK(BM_Crba);
BENCHMARK(BM_NonLinearEffects);
BENCHMARK(BM_Rnea);
BENCHMARK(BM_GeneralizedGravity);
BENCHMARK(BM_CoriolisMatrix);
BENCHMARK(BM_CentroidalMap);
BENCHMARK(BM_CentroidalMapTimeVariation);
BENCHMARK(BM_ForwardDynamicsCholesky);
BENCHMARK(BM_CentroidalCoordinates);
BENCHMARK(BM_FullControlTick);
BENCHMARK(BM_FullControlTickWithCentroidalCoordinates);

}  // namespace

BENCHMARK_MAIN();
