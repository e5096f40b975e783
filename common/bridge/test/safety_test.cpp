#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "toro/bridge/safety.hpp"

using namespace toro::bridge;

namespace {
CommandLimits limits3() {
  CommandLimits l;
  l.num_joints = 3;
  l.max_damping = 50.0;
  l.max_tick_lag = 2;
  return l;
}
}  // namespace

TEST(BridgeSafety, AcceptsAWellFormedCommandWithinTheTickWindow) {
  const std::vector<double> tau{1.0, -2.0, 3.0}, d{1.0, 2.0, 3.0};
  EXPECT_EQ(checkCommand(tau, d, 10, 10, limits3()), CommandVerdict::kOk);
  EXPECT_EQ(checkCommand(tau, d, 8, 10, limits3()), CommandVerdict::kOk);
  EXPECT_EQ(checkCommand(tau, {}, 10, 10, limits3()), CommandVerdict::kOk);
}

TEST(BridgeSafety, RejectsEveryMalformedCase) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<double> ok{0, 0, 0};
  EXPECT_EQ(checkCommand(std::vector<double>{0, 0}, ok, 1, 1, limits3()), CommandVerdict::kWrongSize);
  EXPECT_EQ(checkCommand(ok, std::vector<double>{0}, 1, 1, limits3()), CommandVerdict::kWrongSize);
  EXPECT_EQ(checkCommand(std::vector<double>{0, nan, 0}, ok, 1, 1, limits3()), CommandVerdict::kNonFiniteTorque);
  EXPECT_EQ(checkCommand(std::vector<double>{0, 0, -inf}, ok, 1, 1, limits3()), CommandVerdict::kNonFiniteTorque);
  EXPECT_EQ(checkCommand(ok, std::vector<double>{nan, 0, 0}, 1, 1, limits3()), CommandVerdict::kNonFiniteDamping);
  EXPECT_EQ(checkCommand(ok, std::vector<double>{-1, 0, 0}, 1, 1, limits3()), CommandVerdict::kDampingOutOfRange);
  EXPECT_EQ(checkCommand(ok, std::vector<double>{51, 0, 0}, 1, 1, limits3()), CommandVerdict::kDampingOutOfRange);
  EXPECT_EQ(checkCommand(ok, ok, 7, 10, limits3()), CommandVerdict::kStaleTick);
  EXPECT_EQ(checkCommand(ok, ok, 11, 10, limits3()), CommandVerdict::kFutureTick);
}

TEST(BridgeSafety, SupervisorIsStickyUntilRearm) {
  SafetySupervisor s;
  EXPECT_FALSE(s.safe());
  s.trip(kSafeCommandTimeout);
  s.trip(kSafeDeadlineMissed);
  EXPECT_TRUE(s.safe());
  EXPECT_EQ(s.reasons(), kSafeCommandTimeout | kSafeDeadlineMissed);
  EXPECT_TRUE(s.rearm());
  EXPECT_FALSE(s.safe());
  EXPECT_FALSE(s.rearm());
  EXPECT_EQ(s.rearmCount(), 2u);
}

TEST(BridgeSafety, DampingTorqueOpposesVelocityAndRespectsLimits) {
  const std::vector<double> qd{2.0, -1.0, std::numeric_limits<double>::quiet_NaN()};
  const std::vector<double> d{10.0, 10.0, 10.0}, lim{5.0, 50.0, 5.0};
  std::vector<double> out(3);
  safeDampingTorque(qd, d, lim, out);
  EXPECT_DOUBLE_EQ(out[0], -5.0);  // -20 clamped to the 5 N·m limit
  EXPECT_DOUBLE_EQ(out[1], 10.0);
  EXPECT_DOUBLE_EQ(out[2], 0.0);   // a non-finite measurement never produces torque
}

TEST(BridgeSafety, ClampCountsSaturatedJoints) {
  const std::vector<double> tau{10.0, -10.0, 1.0}, lim{5.0, 5.0, 5.0};
  std::vector<double> out(3);
  EXPECT_EQ(clampTorque(tau, lim, out), 2u);
  EXPECT_DOUBLE_EQ(out[0], 5.0);
  EXPECT_DOUBLE_EQ(out[1], -5.0);
  EXPECT_DOUBLE_EQ(out[2], 1.0);
}
