// cam_optimizer's message conversion (node/convert.hpp) and cam.csv rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include <toro/model/robot_model.hpp>

#include "convert.hpp"
#include "toro/cam_optimizer/record.hpp"

namespace {
using namespace toro;
using namespace toro::cam;

msg::PlannerCommand plannerCommand() {
  msg::PlannerCommand p;
  p.header().time(3.5);
  p.phase(msg::PHASE_RISE);
  p.active_contacts() = {true, true, false, true};
  p.com_position_ref().x(0.12);
  p.com_velocity_ref().z(0.4);
  p.com_impedance_mask() = {false, true, true};
  p.waist_orientation_ref().w(1.0);
  p.cam_ref().y(-2.5);
  p.joint_position_ref().assign(kNumJoints, 0.3);
  p.joint_velocity_ref().assign(kNumJoints, -0.1);
  return p;
}

TEST(CamConvert, PlanAndEstimateReachTheInput) {
  msg::EstimatedState e;
  e.valid(true);
  e.base_position().z(0.8);
  e.base_orientation().w(1.0);
  e.joint_position().assign(kNumJoints, 0.6);
  MotionInput in;
  toInput(plannerCommand(), &e, in);
  EXPECT_DOUBLE_EQ(in.time, 3.5);
  EXPECT_EQ(in.phase, Phase::kRise);
  EXPECT_TRUE(in.active_contacts[3]);
  EXPECT_FALSE(in.active_contacts[2]);
  EXPECT_DOUBLE_EQ(in.com_position_ref.x(), 0.12);
  EXPECT_DOUBLE_EQ(in.com_velocity_ref.z(), 0.4);
  EXPECT_FALSE(in.com_impedance_mask[0]);
  EXPECT_DOUBLE_EQ(in.cam_ref.y(), -2.5);
  EXPECT_EQ(in.num_joint_refs, kNumJoints);
  EXPECT_DOUBLE_EQ(in.joint_velocity_ref[26], -0.1);
  EXPECT_TRUE(in.estimate_valid);
  EXPECT_DOUBLE_EQ(in.base_position.z(), 0.8);
  EXPECT_DOUBLE_EQ(in.joint_position[7], 0.6);
}

TEST(CamConvert, MissingEstimateOrShortReferencesAreSaidNotHidden) {
  msg::PlannerCommand p = plannerCommand();
  p.joint_velocity_ref().assign(3, 0.0);
  MotionInput in;
  toInput(p, nullptr, in);
  EXPECT_EQ(in.num_joint_refs, 0u);  // the optimizer refuses it (kInvalidReference)
  EXPECT_FALSE(in.estimate_valid);
}

TEST(CamConvert, OutputReachesTheMotionCommandWithThePlanPhase) {
  MotionInput in;
  in.phase = Phase::kPush;
  MotionOutput r;
  r.status = MotionStatus::kFallback;
  r.active_contacts = {true, false, true, false};
  r.com_acceleration = {0.0, 0.0, -1.0};
  r.joint_position.fill(0.2);
  r.cam_achieved = {0.0, 4.0, 0.0};
  msg::MotionCommand m;
  toMsg(in, r, m);
  EXPECT_EQ(m.phase(), msg::PHASE_PUSH);
  EXPECT_EQ(m.status(), msg::MOTION_FALLBACK);
  EXPECT_TRUE(m.active_contacts()[2]);
  EXPECT_DOUBLE_EQ(m.com_acceleration_cmd().z(), -1.0);
  ASSERT_EQ(m.joint_position_cmd().size(), kNumJoints);
  EXPECT_DOUBLE_EQ(m.joint_position_cmd()[13], 0.2);
  EXPECT_DOUBLE_EQ(m.cam_achieved().y(), 4.0);
}

TEST(CamRecord, ARowRecordsTheArmJointsByName) {
  const model::Model model = model::loadRobotModel(TORO_URDF_PATH);
  const MotionRecord record(model);
  MotionInput in;
  in.time = 1.0;
  MotionOutput r;
  r.joint_position[model.jointId("l_elbow")] = -1.25;
  const auto cols = recordColumns();
  std::vector<double> row(cols.size(), 0.0);
  record.fill(7, in, r, row);
  const auto col = std::find(cols.begin(), cols.end(), "l_elbow_cmd") - cols.begin();
  EXPECT_DOUBLE_EQ(row[static_cast<std::size_t>(col)], -1.25);
  EXPECT_DOUBLE_EQ(row[0], 7.0);
}

}  // namespace
