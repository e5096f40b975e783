#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "toro/sim/placeholder_plant.hpp"

using toro::sim::PlaceholderJointPlant;

TEST(SimPlaceholderPlant, ConstantTorqueReachesViscousTerminalVelocity) {
  PlaceholderJointPlant::Config c;
  c.viscous = 2.0;
  PlaceholderJointPlant p(c);
  std::vector<double> tau(toro::kNumJoints, 0.0);
  tau[3] = 4.0;
  for (int k = 0; k < 10000; ++k) p.step(tau);  // 10 s >> time constant 0.5 s
  toro::sim::SensorReadout r;
  p.sizeReadout(r);
  p.read(r);
  EXPECT_NEAR(r.joint_velocity[3], 2.0, 1e-6);  // tau / b
  EXPECT_DOUBLE_EQ(r.joint_velocity[0], 0.0);
  EXPECT_DOUBLE_EQ(r.joint_torque[3], 4.0);
  EXPECT_NEAR(p.time(), 10.0, 1e-9);
}

TEST(SimPlaceholderPlant, DampingBringsAMovingJointToRest) {
  PlaceholderJointPlant p(PlaceholderJointPlant::Config{});
  std::vector<double> q(toro::kNumJoints, 0.0), qd(toro::kNumJoints, 1.0), tau(toro::kNumJoints, 0.0);
  p.setState(q, qd);
  toro::sim::SensorReadout r;
  p.sizeReadout(r);
  for (int k = 0; k < 5000; ++k) {
    p.read(r);
    for (std::size_t i = 0; i < tau.size(); ++i) tau[i] = -5.0 * r.joint_velocity[i];
    p.step(tau);
  }
  p.read(r);
  EXPECT_LT(std::abs(r.joint_velocity[0]), 1e-6);
}

TEST(SimPlaceholderPlant, RejectsBadConfig) {
  PlaceholderJointPlant::Config c;
  c.inertia = 0.0;
  EXPECT_THROW(PlaceholderJointPlant{c}, std::invalid_argument);
}
