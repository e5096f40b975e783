// state_estimator's message conversion (node/convert.hpp), when a WbcStatus feeds the observer
// (wbc_feedback.hpp) and the pairing of estimates with ground truth (truth_comparison.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "convert.hpp"
#include "toro/state_estimator/truth_comparison.hpp"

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

TEST(TruthComparison, EstimatesWaitForTheTruthOfTheirTickThenAreRecordedWithout) {
  TruthComparison c(nullptr);
  EstimateFrame e;
  e.valid = true;
  e.com = {0.0, 0.0, 1.0};
  c.addEstimate(recordOf(10, e));
  c.settle(10, false);
  EXPECT_EQ(c.errors().count(), 0u);  // its truth may still come
  c.addTruth(10, {0.0, 0.0, 1.002}, {}, {});
  c.settle(11, false);
  ASSERT_EQ(c.errors().count(), 1u);
  EXPECT_NEAR(c.errors().maxComError(), 0.002, 1e-12);
  c.addEstimate(recordOf(11, e));  // its truth never comes
  c.settle(11 + TruthComparison::kTruthMatchTicks, false);
  EXPECT_EQ(c.errors().count(), 1u);  // recorded without truth, not compared
  c.addEstimate(recordOf(30, e));
  c.addTruth(30, {0.0, 0.0, 1.0}, {}, {});
  c.settle(30, true);
  EXPECT_EQ(c.errors().count(), 2u);
}

}  // namespace
