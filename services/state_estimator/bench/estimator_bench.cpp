// Time of one state-estimator step on toro.urdf (Google Benchmark; not run by ctest).
//   state_estimator_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "synthetic_robot.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/com_observer.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace {
using namespace toro::estimation;

struct Fixture {
  toro::model::Model model = toro::model::loadModelFromUrdfFile(TORO_URDF_PATH);
  EstimatorConfig config = toro::core::loadConfig<EstimatorConfig>(TORO_ESTIMATOR_CONFIG);
  std::vector<SensorFrame> frames;
  std::vector<TruthFrame> truths;
  Fixture() {
    testing::SyntheticRobot robot(model);
    for (int k = 0; k < 1000; ++k) {
      const double t = 0.001 * k;
      testing::BaseMotion b;
      b.p = robot.standingBasePosition() + Eigen::Vector3d(0.02, 0.01, 0.01) * std::sin(6.0 * t);
      b.pd = Eigen::Vector3d(0.12, 0.06, 0.06) * std::cos(6.0 * t);
      b.pdd = -Eigen::Vector3d(0.72, 0.36, 0.36) * std::sin(6.0 * t);
      robot.set(b);
      frames.push_back(robot.sensors(t, testing::standingForces(model)));
      truths.push_back(robot.truth());
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_EstimatorStep(benchmark::State& state) {
  Fixture& f = fixture();
  StateEstimator est(f.model, f.config);
  EstimateFrame out;
  const CoMForceFeedback force{true, {0.0, 0.0, f.model.total_mass * 9.81}};
  std::size_t k = 0;
  for (auto _ : state) {
    est.step(f.frames[k], force, out);
    benchmark::DoNotOptimize(out);
    k = (k + 1) % f.frames.size();  // wrapping makes a jump in time and state; harmless for timing
  }
}
BENCHMARK(BM_EstimatorStep)->Unit(benchmark::kMicrosecond);

void BM_EstimatorStepFromTruth(benchmark::State& state) {
  Fixture& f = fixture();
  StateEstimator est(f.model, f.config);
  EstimateFrame out;
  std::size_t k = 0;
  for (auto _ : state) {
    est.stepFromTruth(f.frames[k], f.truths[k], out);
    benchmark::DoNotOptimize(out);
    k = (k + 1) % f.frames.size();
  }
}
BENCHMARK(BM_EstimatorStepFromTruth)->Unit(benchmark::kMicrosecond);

void BM_ComObserverUpdate(benchmark::State& state) {
  CoMObserver obs(25.0, 10.0);
  const Eigen::Vector3d x(0.1, 0.0, 0.9), xd(0.2, 0.0, 0.0), a(1.0, 0.0, 0.0);
  for (auto _ : state) {
    obs.update(x, xd, a, 0.001);
    benchmark::DoNotOptimize(obs.position());
  }
}
BENCHMARK(BM_ComObserverUpdate)->Unit(benchmark::kMicrosecond);

// The estimator's per-tick recording: one estimate recorded as an estimator.csv row
// (recording::CsvRecorder into /dev/null; its writer thread does the I/O).
void BM_EstimatorRecord(benchmark::State& state) {
  toro::recording::CsvRecorder rec("/dev/null", recordColumns());
  std::array<double, kRecordColumns> row{};
  EstimateFrame e;
  e.valid = true;
  e.com = {0.123456789, -0.0123456, 0.91234};
  std::uint64_t k = 0;
  for (auto _ : state) {
    fillRecord(recordOf(k, e), row);
    rec.record(row);
    ++k;
  }
  state.counters["dropped_rows"] = static_cast<double>(rec.droppedRows());
}
BENCHMARK(BM_EstimatorRecord)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
