// Real-time promise: once constructed, StateEstimator::step/stepFromTruth and the recording's tick path
// (recordOf, fillRecord: the estimator.csv rows recorded into recording::CsvRecorder, including its buffer
// hand-offs to the writer thread) do not touch the heap.
// Counted by interposing malloc & co (Eigen and operator new allocate through them in glibc), in every
// thread of the process.
#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"

#include <array>
#include <atomic>
#include <cstdlib>
#include <memory>

#include "synthetic_robot.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"
#include "toro/testing/files.hpp"

using toro::testing::g_allocations;
using toro::testing::g_counting;

namespace toro::estimation {
namespace {

using testing::BaseMotion;
using testing::SyntheticRobot;

TEST(StateEstimatorAlloc, StepsDoNotAllocate) {
  const model::Model m = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  const EstimatorConfig config = core::loadConfig<EstimatorConfig>(TORO_ESTIMATOR_CONFIG);
  SyntheticRobot robot(m);
  // Precompute the sensor sequence (the generator allocates): standing, a sinusoid, single support.
  std::vector<SensorFrame> frames;
  std::vector<TruthFrame> truths;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.001 * k;
    BaseMotion b;
    b.p = robot.standingBasePosition() + Eigen::Vector3d(0.01, 0.0, 0.01) * std::sin(6.0 * t);
    b.pd = Eigen::Vector3d(0.06, 0.0, 0.06) * std::cos(6.0 * t);
    robot.set(b);
    auto f = testing::standingForces(m);
    if (k > 200 && k < 300) f[1] = 0.0;  // left lift-off and touch-down
    if (k < 5) f[1] = 0.0;               // not initialised for the first ticks
    frames.push_back(robot.sensors(t, f));
    truths.push_back(robot.truth());
  }
  StateEstimator est(m, config);
  StateEstimator truth_est(m, config);
  const toro::testing::TempDir dir("estimator_alloc");
  // Small buffers (about 100 rows each): the 400 ticks hand several of them to the writer thread.
  recording::CsvRecorder rec((dir.path() / "estimator.csv").string(), recordColumns(), 64 << 10);
  std::array<double, kRecordColumns> row{};
  EstimateFrame out, truth_out;
  const CoMForceFeedback force{true, {0.0, 0.0, m.total_mass * 9.81}};
  g_allocations = 0;
  g_counting = true;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    est.step(frames[k], k % 2 ? force : CoMForceFeedback{}, out);
    truth_est.stepFromTruth(frames[k], truths[k], truth_out);
    fillRecord(recordOf(k, out), row);
    rec.record(row);
  }
  rec.flush();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(est.initialised());
  // The writer may fall behind this tight loop (no 1 ms tick between rows) and drop rows: counted, never lost
  // silently.
  EXPECT_EQ(rec.rows() + rec.droppedRows(), frames.size());
  EXPECT_GT(rec.rows(), 0u);
}

}  // namespace
}  // namespace toro::estimation
