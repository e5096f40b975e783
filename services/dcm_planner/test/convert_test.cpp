// dcm_planner's message conversion (node/convert.hpp) and planner.csv rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "convert.hpp"
#include "toro/dcm_planner/record.hpp"

namespace {
using namespace toro;
using namespace toro::planning;

TEST(PlannerConvert, PhasesAndCausesMapToTheIdl) {
  EXPECT_EQ(toMsg(Phase::kIdle), msg::PHASE_IDLE);
  EXPECT_EQ(toMsg(Phase::kHold), msg::PHASE_HOLD);
  EXPECT_EQ(toMsg(Phase::kPush), msg::PHASE_PUSH);
  EXPECT_EQ(toMsg(Phase::kRise), msg::PHASE_RISE);
  EXPECT_EQ(toMsg(Phase::kStanding), msg::PHASE_STANDING);
  EXPECT_EQ(toMsg(Phase::kAbort), msg::PHASE_ABORT);
  EXPECT_EQ(toMsg(SwitchCause::kDcmCondition), msg::SWITCH_DCM_CONDITION);
  EXPECT_EQ(toMsg(SwitchCause::kFixedTime), msg::SWITCH_FIXED_TIME);
  EXPECT_EQ(toMsg(SwitchCause::kPushTimeout), msg::SWITCH_NOT_REACHED);  // the IDL has no timeout cause
}

TEST(PlannerConvert, EstimateFieldsReachTheInput) {
  msg::EstimatedState e;
  e.header().time(1.25);
  e.valid(true);
  e.com_position().x(0.1);
  e.com_velocity().y(0.2);
  e.com_acceleration().z(0.3);
  e.dcm().x(0.4);
  e.vrp().y(0.5);
  e.dcm_time_constant(0.31);
  e.base_orientation().w(0.6);
  e.joint_position().assign(5, 0.7);  // too few joints: the rest is zero, the count tells
  PlannerInput in;
  in.q.fill(9.0);
  toInput(e, in);
  EXPECT_DOUBLE_EQ(in.time, 1.25);
  EXPECT_TRUE(in.estimate_valid);
  EXPECT_DOUBLE_EQ(in.com.x, 0.1);
  EXPECT_DOUBLE_EQ(in.com_velocity.y, 0.2);
  EXPECT_DOUBLE_EQ(in.com_acceleration.z, 0.3);
  EXPECT_DOUBLE_EQ(in.dcm.x, 0.4);
  EXPECT_DOUBLE_EQ(in.vrp.y, 0.5);
  EXPECT_DOUBLE_EQ(in.dcm_time_constant, 0.31);
  EXPECT_DOUBLE_EQ(in.base_orientation.w, 0.6);
  EXPECT_EQ(in.num_joints, 5u);
  EXPECT_DOUBLE_EQ(in.q[4], 0.7);
  EXPECT_DOUBLE_EQ(in.q[5], 0.0);
}

TEST(PlannerConvert, OperatorRequestsAreClassified) {
  msg::OperatorRequest r;
  r.command(msg::OP_START_STANDUP);
  EXPECT_EQ(classify(r), RequestKind::kStartStandUp);
  r.duration(1.0);
  EXPECT_EQ(classify(r), RequestKind::kMalformedStart);
  r.duration(0.0);
  r.force().x(5.0);
  EXPECT_EQ(classify(r), RequestKind::kMalformedStart);
  r.force().x(0.0);
  r.body("pelvis");
  EXPECT_EQ(classify(r), RequestKind::kMalformedStart);
  msg::OperatorRequest push;
  push.command(msg::OP_PUSH);
  EXPECT_EQ(classify(push), RequestKind::kOther);
  msg::OperatorRequest unknown;
  unknown.command(static_cast<msg::OperatorCommand>(static_cast<int>(msg::OP_PUSH) + 3));
  EXPECT_EQ(classify(unknown), RequestKind::kUnknownCommand);
}

TEST(PlannerRecord, ARowHasEveryColumnAndThePhaseNumber) {
  PhasePlanner planner(core::loadConfig<PlannerConfig>(std::string(TORO_PLANNER_CONFIG_DIR) + "/wall.yaml"));
  PlannerInput in;
  in.time = 0.5;
  PlannerOutput out;
  out.phase = Phase::kRise;
  out.com_position_ref = {1.0, 2.0, 3.0};
  std::vector<double> row(recordColumns().size(), -1.0);
  fillRecord(42, in, out, planner, row);
  const auto cols = recordColumns();
  auto at = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name;
    return row[static_cast<std::size_t>(it - cols.begin())];
  };
  EXPECT_DOUBLE_EQ(at("tick"), 42.0);
  EXPECT_DOUBLE_EQ(at("time"), 0.5);
  EXPECT_DOUBLE_EQ(at("phase"), static_cast<double>(msg::PHASE_RISE));
  EXPECT_DOUBLE_EQ(at("com_ref_y"), 2.0);
  EXPECT_EQ(cols.back(), "z_f");
}

}  // namespace
