// (f) WholeBodyController::step performs no heap allocation. This executable interposes the C allocator
// (operator new and Eigen both end up in malloc) and counts calls while counting is on.
#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "wbc_test_support.hpp"

using toro::testing::g_allocations;
using toro::testing::g_counting;

namespace toro::wbc {
namespace {

// Counts allocations made by `n` steps with inputs produced by `prepare(k, in)` (prepare itself is
// outside the counted region).
template <class Prepare>
long allocationsOverSteps(WholeBodyController& wbc, WbcInput& in, WbcOutput& out, int n, Prepare prepare) {
  long total = 0;
  for (int k = 0; k < n; ++k) {
    prepare(k, in);
    g_allocations = 0;
    g_counting = true;
    wbc.step(in, out);
    g_counting = false;
    total += g_allocations.load();
  }
  return total;
}

TEST(WbcAlloc, StepDoesNotAllocate) {
  const model::Model& m = test::toroModel();
  WholeBodyController wbc(m, test::scenarioConfig("wall"));
  WbcInput in = test::restInput(m, test::wallConfiguration(), true);
  WbcOutput out(m);
  const WbcInput base = in;
  // Four contacts with a moving command, hand release and re-contact (ramps), a displaced CoM.
  const long n = allocationsOverSteps(wbc, in, out, 400, [&](int k, WbcInput& x) {
    x.com_position_cmd = base.com_position_cmd + Eigen::Vector3d(0.01 * std::sin(0.01 * k), 0.0, 0.0);
    x.com_acceleration_cmd = Eigen::Vector3d(-1.0, 0.0, 0.0);
    x.v[8] = 0.1 * std::cos(0.02 * k);
    x.active_contacts[kRightHand] = k < 100 || k > 250;
    x.active_contacts[kLeftHand] = k < 150;
    x.com_impedance_mask[0] = k > 50;
  });
  EXPECT_EQ(n, 0);
  EXPECT_NE(out.status, WbcStepStatus::kFailed);
}

TEST(WbcAlloc, FallbackFailureAndInvalidInputDoNotAllocate) {
  const model::Model& m = test::toroModel();
  WbcConfig cfg = test::scenarioConfig("stand");
  cfg.torque_limit_fraction = 1e-6;
  cfg.feet.min_normal_force = 100.0;
  WholeBodyController wbc(m, cfg);
  WbcInput in = test::restInput(m, test::standingConfiguration(), false);
  WbcOutput out(m);
  const long n = allocationsOverSteps(wbc, in, out, 30, [&](int k, WbcInput& x) {
    x.active_contacts = {k > 0, false, false, false};
    x.v[0] = k == 20 ? std::nan("") : 0.0;
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(out.status, WbcStepStatus::kFailed);
  g_allocations = 0;
  g_counting = true;
  wbc.reset();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace toro::wbc
