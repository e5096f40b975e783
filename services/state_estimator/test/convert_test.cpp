// state_estimator's message conversion (node/convert.hpp), when and which WbcStatus feeds the observer
// (wbc_feedback.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "convert.hpp"
#include "toro/state_estimator/wbc_feedback.hpp"

namespace {
using namespace toro;
using namespace toro::estimation;

TEST(EstimatorConvert, RobotStateReachesTheFrameAndMissingVelocitiesAreNaN) {
  msg::RobotState s;
  s.header().time(2.0);
  s.joint_position().assign(kNumJoints, 0.25);
  s.joint_velocity().assign(3, 1.5);  // short: the estimator must see the gap
  s.joint_torque().assign(kNumJoints, -4.0);
  s.imu().angular_velocity().z(0.7);
  s.contacts()[2].measured_wrench().force().x(11.0);
  SensorFrame f;
  toFrame(s, f);
  EXPECT_DOUBLE_EQ(f.time, 2.0);
  EXPECT_EQ(f.num_joints, kNumJoints);
  EXPECT_DOUBLE_EQ(f.q[10], 0.25);
  EXPECT_DOUBLE_EQ(f.qd[2], 1.5);
  EXPECT_TRUE(std::isnan(f.qd[3]));
  EXPECT_DOUBLE_EQ(f.tau[26], -4.0);
  EXPECT_DOUBLE_EQ(f.imu_angular_velocity.z, 0.7);
  EXPECT_DOUBLE_EQ(f.contact_force[2].x, 11.0);
}

TEST(EstimatorConvert, EstimateReachesTheMessage) {
  EstimateFrame e;
  e.num_joints = kNumJoints;
  e.q.fill(0.5);
  e.com = {0.1, 0.2, 0.9};
  e.dcm_time_constant = 0.3;
  e.contact[1] = true;
  e.valid = true;
  msg::EstimatedState m;
  toMsg(e, m);
  EXPECT_EQ(m.joint_position().size(), kNumJoints);
  EXPECT_DOUBLE_EQ(m.joint_position()[5], 0.5);
  EXPECT_DOUBLE_EQ(m.com_position().z(), 0.9);
  EXPECT_DOUBLE_EQ(m.dcm_time_constant(), 0.3);
  EXPECT_TRUE(m.contact_states()[1]);
  EXPECT_FALSE(m.contact_states()[0]);
  EXPECT_TRUE(m.valid());
}

TEST(WbcFeedback, TheAchievedForceFeedsTheObserverOnlyFromAnAppliedSolution) {
  msg::WbcStatus st;
  st.com_wrench_achieved().force().z(777.0);
  st.qp_status(msg::QP_OPTIMAL);
  EXPECT_TRUE(feedbackFrom(toWbcReport(st)).available);
  EXPECT_DOUBLE_EQ(feedbackFrom(toWbcReport(st)).force.z, 777.0);
  st.qp_status(msg::QP_ITERATION_LIMIT);
  EXPECT_TRUE(feedbackFrom(toWbcReport(st)).available);
  st.qp_status(msg::QP_INFEASIBLE);  // not solved, no fallback: nothing was applied
  EXPECT_FALSE(feedbackFrom(toWbcReport(st)).available);
  st.fallback_ticks(2);  // ... unless the last good solution was
  EXPECT_TRUE(feedbackFrom(toWbcReport(st)).available);
  msg::WbcStatus damping;  // a damping fallback reports zero: no support, not free fall
  damping.qp_status(msg::QP_OPTIMAL);
  EXPECT_FALSE(feedbackFrom(toWbcReport(damping)).available);
}

// A report that says which tick it came from: its force's z.
WbcReport reportOfTick(std::uint64_t tick) {
  WbcReport r;
  r.qp_solved = true;
  r.com_force_achieved = {0.0, 0.0, static_cast<double>(tick)};
  return r;
}

double appliedTick(const WbcReportHistory& h, std::uint64_t k, std::uint64_t delay) {
  const WbcReport* r = h.appliedBefore(k, delay);
  return r ? r->com_force_achieved.z : -1.0;
}

TEST(WbcReportHistory, TheObserverTakesTheCommandThatDroveTheStepIntoTheState) {
  WbcReportHistory h;
  for (std::uint64_t t = 0; t <= 20; ++t) h.add(t, reportOfTick(t));
  // RobotState(21): with the robot's delay the step into it applied the command of tick 19, without any
  // delay that of 20 (the newest).
  EXPECT_EQ(appliedTick(h, 21, 1), 19.0);
  EXPECT_EQ(appliedTick(h, 21, 0), 20.0);
  // The first command drives every step before it (lockstep with the delay: the first two).
  WbcReportHistory first;
  first.add(0, reportOfTick(0));
  first.add(1, reportOfTick(1));
  EXPECT_EQ(appliedTick(first, 1, 1), 0.0);
  EXPECT_EQ(appliedTick(first, 1, 0), 0.0);
  EXPECT_EQ(appliedTick(first, 2, 1), 0.0);
  EXPECT_EQ(appliedTick(first, 2, 0), 1.0);
  EXPECT_EQ(first.appliedBefore(0, 1), nullptr);  // no step yet
  EXPECT_EQ(first.appliedBefore(0, 0), nullptr);
}

TEST(WbcReportHistory, ALateCommandLeavesTheOneTheBridgeHeldWithinItsWatchdog) {
  WbcReportHistory h;
  for (std::uint64_t t = 0; t <= 10; ++t) h.add(t, reportOfTick(t));
  // Ticks 11-14 never computed (the wbc was late): the bridge held 10 for up to kMaxHeld ticks.
  EXPECT_EQ(appliedTick(h, 12, 1), 10.0);
  EXPECT_EQ(appliedTick(h, 12 + WbcReportHistory::kMaxHeld, 1), 10.0);
  EXPECT_EQ(h.appliedBefore(13 + WbcReportHistory::kMaxHeld, 1), nullptr);  // older: not what acted
  // A report of a tick far newer than the target takes its slot; it is not mistaken for the target's.
  h.add(10 + WbcReportHistory::kCapacity, reportOfTick(10 + WbcReportHistory::kCapacity));
  EXPECT_EQ(appliedTick(h, 12, 1), 9.0);
  // A repeated tick (re-published) replaces the earlier report.
  WbcReport again = reportOfTick(9);
  again.com_force_achieved.x = 5.0;
  h.add(9, again);
  ASSERT_NE(h.appliedBefore(11, 1), nullptr);
  EXPECT_EQ(h.appliedBefore(11, 1)->com_force_achieved.x, 5.0);
}

}  // namespace
