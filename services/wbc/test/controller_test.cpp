#include <gtest/gtest.h>

#include "toro/wbc/controller.hpp"

TEST(WbcPlaceholder, DampingOpposesEveryJointVelocity) {
  toro::wbc::DampingPlaceholderController c(4.0);
  toro::wbc::WbcInput in;
  in.num_joints = 27;
  for (std::size_t i = 0; i < 27; ++i) in.qd[i] = static_cast<double>(i) - 13.0;
  toro::wbc::WbcOutput out;
  c.step(in, out);
  ASSERT_EQ(out.num_joints, 27u);
  for (std::size_t i = 0; i < 27; ++i) EXPECT_DOUBLE_EQ(out.torque[i], -4.0 * in.qd[i]);
  EXPECT_FALSE(out.qp_run);
  EXPECT_THROW(toro::wbc::DampingPlaceholderController(-1.0), std::invalid_argument);
}
