#include <gtest/gtest.h>

#include "toro/cam_optimizer/optimizer.hpp"

TEST(CamOptimizerPassThrough, CopiesReferencesAndSaysItDidNotOptimize) {
  toro::cam::MotionOptimizer opt;
  toro::cam::MotionReference ref;
  ref.com_position = {0.1, 0.0, 0.8};
  ref.num_joints = 27;
  ref.joint_position[16] = 1.2;
  toro::cam::MotionCommand out;
  out.optimized = true;
  out.joint_velocity[3] = 9.0;
  opt.step(ref, out);
  EXPECT_DOUBLE_EQ(out.reference.com_position.x, 0.1);
  EXPECT_DOUBLE_EQ(out.reference.joint_position[16], 1.2);
  EXPECT_DOUBLE_EQ(out.joint_velocity[3], 0.0);
  EXPECT_FALSE(out.optimized);
}
