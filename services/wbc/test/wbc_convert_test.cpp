// The wbc's tick decision (tick.hpp) and its message conversion (node/convert.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "convert.hpp"
#include "wbc_test_support.hpp"

namespace {
using namespace toro;
using namespace toro::wbc;
using namespace toro::wbc::test;

msg::EstimatedState estimateOf(const model::Model& m, bool valid) {
  msg::EstimatedState e;
  e.valid(valid);
  e.base_orientation().w(1.0);
  e.base_position().z(0.9);
  e.joint_position().assign(static_cast<std::size_t>(m.njoints), 0.0);
  e.joint_velocity().assign(static_cast<std::size_t>(m.njoints), 0.0);
  return e;
}

TEST(WbcConvert, TheInputIsCheckedBeforeTheControllerSeesIt) {
  const model::Model& m = toroModel();
  WbcInput in(m);
  msg::MotionCommand mc;
  bool held = false;
  EXPECT_EQ(toInput(estimateOf(m, false), mc, in, held), InputCheck::kNoValidEstimate);
  msg::EstimatedState short_e = estimateOf(m, true);
  short_e.joint_velocity().resize(3);
  EXPECT_EQ(toInput(short_e, mc, in, held), InputCheck::kBadJointCount);
  mc.com_position_cmd().x(0.05);
  EXPECT_EQ(toInput(estimateOf(m, true), mc, in, held), InputCheck::kOk);
  EXPECT_TRUE(held);  // no joint command: the free joints hold where they are
  EXPECT_DOUBLE_EQ(in.com_position_cmd.x(), 0.05);
  EXPECT_DOUBLE_EQ(in.joint_position_cmd.norm(), in.q.tail(m.njoints).norm());
  mc.joint_position_cmd().assign(static_cast<std::size_t>(m.njoints), 0.1);
  mc.joint_velocity_cmd().assign(static_cast<std::size_t>(m.njoints), 0.0);
  EXPECT_EQ(toInput(estimateOf(m, true), mc, in, held), InputCheck::kOk);
  EXPECT_FALSE(held);
  EXPECT_DOUBLE_EQ(in.joint_position_cmd[4], 0.1);
}

TEST(WbcTick, NoValidEstimateMeansDampingWithoutAQp) {
  const model::Model& m = toroModel();
  WholeBodyController controller(m, scenarioConfig("stand"));
  WbcInput in(m);
  WbcOutput out(m);
  const TickDecision d = runTick(controller, InputCheck::kNoValidEstimate, in, out);
  EXPECT_FALSE(d.torque);
  EXPECT_FALSE(d.qp_run);
  EXPECT_EQ(d.record_status, 4);
  msg::JointCommand cmd;
  msg::WbcStatus st;
  toMsg(d, out, controller.safeDamping(), cmd, st);
  EXPECT_EQ(cmd.mode(), msg::COMMAND_DAMPING);
  ASSERT_EQ(cmd.torque().size(), static_cast<std::size_t>(m.njoints));
  for (double t : cmd.torque()) EXPECT_EQ(t, 0.0);
  EXPECT_DOUBLE_EQ(cmd.damping()[3], controller.safeDamping()[3]);
  EXPECT_EQ(st.qp_status(), msg::QP_NOT_RUN);
}

TEST(WbcTick, AStandingRobotGetsTorquesAndTheStatusSaysSo) {
  const model::Model& m = toroModel();
  WholeBodyController controller(m, scenarioConfig("stand"));
  const WbcInput in = restInput(m, standingConfiguration(), false);
  WbcOutput out(m);
  const TickDecision d = runTick(controller, InputCheck::kOk, in, out);
  ASSERT_TRUE(d.torque) << toString(out.status);
  EXPECT_EQ(d.record_status, 0);
  msg::JointCommand cmd;
  msg::WbcStatus st;
  toMsg(d, out, controller.safeDamping(), cmd, st);
  EXPECT_EQ(cmd.mode(), msg::COMMAND_TORQUE);
  EXPECT_DOUBLE_EQ(cmd.torque()[3], out.tau[3]);
  EXPECT_EQ(st.qp_status(), msg::QP_OPTIMAL);
  EXPECT_DOUBLE_EQ(st.com_wrench_achieved().force().z(), out.com_wrench_achieved[2]);
  EXPECT_GT(st.com_wrench_achieved().force().z(), 500.0);  // it carries the robot
  std::vector<double> row(recordColumns().size(), 0.0);
  fillRecord(9, d, in, st, row);
  EXPECT_DOUBLE_EQ(row[0], 9.0);
  EXPECT_DOUBLE_EQ(row[2], static_cast<double>(msg::QP_OPTIMAL));
}

TEST(WbcTick, AFailedControllerCommandsDampingAndSaysWhy) {
  const model::Model& m = toroModel();
  WholeBodyController controller(m, scenarioConfig("stand"));
  WbcInput in = restInput(m, standingConfiguration(), false);
  in.com_position_cmd.x() = std::nan("");
  WbcOutput out(m);
  const TickDecision d = runTick(controller, InputCheck::kOk, in, out);
  EXPECT_FALSE(d.torque);
  EXPECT_TRUE(d.qp_run);
  EXPECT_EQ(d.record_status, static_cast<std::uint8_t>(WbcStepStatus::kInvalidInput));
  msg::JointCommand cmd;
  msg::WbcStatus st;
  toMsg(d, out, controller.safeDamping(), cmd, st);
  EXPECT_EQ(cmd.mode(), msg::COMMAND_DAMPING);
  EXPECT_EQ(st.qp_status(), msg::QP_INVALID_INPUT);
}

}  // namespace
