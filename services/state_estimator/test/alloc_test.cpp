// Real-time promise: once constructed, StateEstimator::step/stepFromTruth, the error statistics and the
// CSV recorder's append do not touch the heap. Counted by interposing malloc & co (Eigen and operator
// new allocate through them in glibc).
#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <memory>

#include "synthetic_robot.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"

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
  EstimationErrorStats stats;
  const std::string path = ::testing::TempDir() + "/alloc_" + std::to_string(::getpid()) + ".csv";
  EstimatorCsvRecorder rec(path, 1000);
  EstimateFrame out;
  const CoMForceFeedback force{true, {0.0, 0.0, m.total_mass * 9.81}};
  g_allocations = 0;
  g_counting = true;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    est.step(frames[k], k % 2 ? force : CoMForceFeedback{}, out);
    truth_est.stepFromTruth(frames[k], truths[k], out);
    stats.add(out.com, out.com_velocity, truths[k].com, truths[k].com_velocity);
    EstimatorRecord r;
    r.tick = k;
    r.com = out.com;
    r.has_truth = true;
    rec.append(r);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(est.initialised());
  EXPECT_EQ(rec.rowsDropped(), 0u);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace toro::estimation
