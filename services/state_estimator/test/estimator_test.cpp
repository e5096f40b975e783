#include <gtest/gtest.h>

#include <cmath>

#include "toro/state_estimator/estimator.hpp"

using namespace toro::estimation;

TEST(StateEstimatorContacts, HysteresisDoesNotChatterBetweenThresholds) {
  StateEstimator est(StateEstimator::Config{});
  SensorFrame in;
  EstimateFrame out;
  const double profile[] = {0, 20, 35, 20, 12, 9, 25, 31};
  const bool expected[] = {false, false, true, true, true, false, false, true};
  for (int i = 0; i < 8; ++i) {
    in.contact_force[0].z = profile[i];
    est.step(in, out);
    EXPECT_EQ(out.contact[0], expected[i]) << "step " << i << " force " << profile[i];
    EXPECT_FALSE(out.contact[1]);
  }
}

TEST(StateEstimatorBase, AngularVelocityIsRotatedIntoWorld) {
  StateEstimator est(StateEstimator::Config{});
  SensorFrame in;
  EstimateFrame out;
  // pelvis yawed by +90 deg: its x axis points along world y.
  in.imu_orientation = Quat{0, 0, std::sin(M_PI / 4), std::cos(M_PI / 4)};
  in.imu_angular_velocity = Vec3{1.0, 0.0, 0.0};
  est.step(in, out);
  EXPECT_NEAR(out.base_angular_velocity.x, 0.0, 1e-12);
  EXPECT_NEAR(out.base_angular_velocity.y, 1.0, 1e-12);
  EXPECT_NEAR(out.base_angular_velocity.z, 0.0, 1e-12);
  EXPECT_FALSE(out.centroidal_valid);
}

TEST(StateEstimatorConfig, RejectsInvertedHysteresis) {
  StateEstimator::Config c;
  c.contacts[2].on_force = 5.0;
  c.contacts[2].off_force = 10.0;
  EXPECT_THROW(StateEstimator{c}, std::invalid_argument);
}
