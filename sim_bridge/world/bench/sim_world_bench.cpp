// sim_world_bench: cost of one 1 ms control tick of the Bullet world (standing scenario, the configured
// substeps, a PD + gravity-compensation hold computed outside the timed region) and of the readouts.
// Run: <build>/bin/sim_world_bench [--benchmark_min_time=2]
#include <benchmark/benchmark.h>

#include "../test/test_support.hpp"

namespace {

using namespace toro::sim;

struct Fixture {
  std::unique_ptr<BulletWorldPlant> plant;
  std::unique_ptr<test::PostureHoldController> ctl;
  Eigen::VectorXd q, v;
  std::vector<double> tau;
  explicit Fixture(const std::string& scenario) {
    plant = makeBulletWorldPlant(test::shippedScenario(scenario), test::shippedPhysics());
    ctl = std::make_unique<test::PostureHoldController>(plant->model(), plant->initialConfiguration(),
                                                        std::vector<test::Support>{{"r_sole"}, {"l_sole"}});
    q.resize(plant->model().nq);
    v.resize(plant->model().nv);
    tau.assign(plant->numJoints(), 0.0);
  }
};

void stepTick(benchmark::State& state, const std::string& scenario) {
  Fixture f(scenario);
  for (auto _ : state) {
    state.PauseTiming();
    f.plant->state(f.q, f.v);
    f.ctl->compute(f.q, f.v, f.tau);
    state.ResumeTiming();
    f.plant->step(f.tau);
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * f.plant->period(), benchmark::Counter::kIsRate);
}

void BM_StepStand(benchmark::State& state) {
  stepTick(state, "stand");
}
void BM_StepWall(benchmark::State& state) {
  stepTick(state, "wall");
}

void BM_ReadSensors(benchmark::State& state) {
  Fixture f("stand");
  SensorReadout s;
  f.plant->sizeReadout(s);
  for (int k = 0; k < 10; ++k) f.plant->step(f.tau);
  for (auto _ : state) {
    f.plant->read(s);
    benchmark::DoNotOptimize(s.joint_position.data());
  }
}

void BM_ReadGroundTruth(benchmark::State& state) {
  Fixture f("stand");
  GroundTruthReadout g;
  for (int k = 0; k < 10; ++k) f.plant->step(f.tau);
  for (auto _ : state) {
    f.plant->readGroundTruth(g);
    benchmark::DoNotOptimize(&g);
  }
}

}  // namespace

BENCHMARK(BM_StepStand)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepWall)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReadSensors)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ReadGroundTruth)->Unit(benchmark::kNanosecond);
BENCHMARK_MAIN();
