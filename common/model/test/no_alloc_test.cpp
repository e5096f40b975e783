// Real-time promise: once Data is built, the per-tick functions do not touch the heap. Counted by
// interposing malloc/calloc/realloc/free (glibc: Eigen allocates through malloc, operator new too).
#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>

#include "test_util.hpp"

using toro::testing::g_allocations;
using toro::testing::g_counting;

namespace toro::model::testing {
namespace {

TEST(NoAllocation, InterpositionIsActive) {
  g_allocations = 0;
  g_counting = true;
  void* volatile p = std::malloc(64);
  Eigen::VectorXd* volatile v = new Eigen::VectorXd(100);
  g_counting = false;
  delete v;
  std::free(p);
  EXPECT_GE(g_allocations.load(), 2)
      << "the counter must see allocations, else the test below proves nothing";
}

TEST(NoAllocation, PerTickFunctionsDoNotAllocate) {
  for (const auto& [name, model] : testModels(3)) {
    SCOPED_TRACE(name);
    Data data(model);
    std::mt19937 rng(3);
    const Eigen::VectorXd q = randomConfiguration(model, rng);
    const Eigen::VectorXd v = randomVector(model.nv, rng);
    const Eigen::VectorXd a = randomVector(model.nv, rng);
    Eigen::VectorXd q_next(model.nq), dv(model.nv);
    Eigen::MatrixXd J(6, model.nv), Jc(6, model.nv);
    Vector6d sink = Vector6d::Zero();
    double esink = 0.0;
    g_allocations = 0;
    g_counting = true;
    for (int rep = 0; rep < 2; ++rep) {
      forwardKinematics(model, data, q);
      forwardKinematics(model, data, q, v);
      for (int f = 0; f < static_cast<int>(model.frames.size()); ++f) {
        frameJacobian(model, data, f, J);
        sink += frameVelocity(model, data, f) + frameClassicalAccelerationBias(model, data, f);
      }
      centerOfMass(model, data);
      centerOfMassJacobian(model, data);
      crba(model, data);
      rnea(model, data, a);
      nonLinearEffects(model, data);
      computeGeneralizedGravity(model, data);
      computeCoriolisMatrix(model, data);
      forwardDynamics(model, data, a);
      computeCentroidalMap(model, data);
      computeCentroidalMapTimeVariation(model, data);
      esink += kineticEnergy(model, data) + potentialEnergy(model, data);
      if (model.base_type == BaseType::kFloating) {
        computeCentroidalCoordinates(model, data);
        rightMultiplyTinv(model, data, J, Jc);
      }
      integrate(model, q, v, 0.001, q_next);
      difference(model, q, q_next, dv);
      normalizeConfiguration(model, q_next);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << "heap allocations in the real-time functions";
    EXPECT_TRUE(sink.allFinite() && std::isfinite(esink));
  }
}

}  // namespace
}  // namespace toro::model::testing
