// StateEstimator on synthetic sensor sequences generated with toro_model (see synthetic_robot.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "synthetic_robot.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation {
namespace {

using testing::BaseMotion;
using testing::standingForces;
using testing::SyntheticRobot;

constexpr double kT = 0.001;  // [s]

Eigen::Vector3d E(const Vec3& v) {
  return {v.x, v.y, v.z};
}

const model::Model& robotModel() {
  static const model::Model m = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  return m;
}
EstimatorConfig shippedConfig() {
  return core::loadConfig<EstimatorConfig>(TORO_ESTIMATOR_CONFIG);
}

// Controller feedback that exactly supports the robot with CoM acceleration `a` (world).
CoMForceFeedback forceFor(const Eigen::Vector3d& a) {
  const model::Model& m = robotModel();
  const Eigen::Vector3d f = m.total_mass * (a - m.gravity);
  return {true, {f.x(), f.y(), f.z()}};
}

class StateEstimatorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = std::make_unique<SyntheticRobot>(robotModel());
    robot_->set(standing());
  }
  BaseMotion standing() const {
    BaseMotion m;
    m.p = robot_->standingBasePosition();
    return m;
  }
  std::unique_ptr<SyntheticRobot> robot_;
};

TEST_F(StateEstimatorTest, StandingStillInitialisesInTheFeetFrameAndDoesNotDrift) {
  StateEstimator est(robotModel(), shippedConfig());
  EstimateFrame out;
  const TruthFrame truth = robot_->truth();
  const Eigen::Vector3d com = E(truth.com);
  for (int k = 0; k < 500; ++k) {
    est.step(robot_->sensors(k * kT, standingForces(robotModel())), forceFor(Eigen::Vector3d::Zero()), out);
    ASSERT_TRUE(out.valid) << "tick " << k;
    EXPECT_LT((E(out.base_position) - robot_->standingBasePosition()).norm(), 1e-5) << "tick " << k;
    EXPECT_LT((E(out.com) - com).norm(), 1e-5) << "tick " << k;
    EXPECT_LT(E(out.com_velocity).norm(), 1e-9) << "tick " << k;
  }
  // {I}: the standing posture has its sole centres at (0, ±0.11295, 0).
  EXPECT_NEAR(est.soleAnchor(0).x(), 0.0, 1e-5);
  EXPECT_NEAR(est.soleAnchor(0).y(), -0.11295, 1e-5);
  EXPECT_NEAR(est.soleAnchor(1).y(), 0.11295, 1e-5);
  EXPECT_NEAR(est.soleAnchor(0).z(), 0.0, 1e-9);  // mean sole height is 0 by construction
  EXPECT_NEAR(est.soleAnchor(1).z(), 0.0, 1e-5);
  // At rest with the controller holding the weight: no acceleration, DCM = VRP = CoM.
  EXPECT_LT(E(out.com_acceleration).norm(), 1e-9);
  EXPECT_LT((E(out.dcm) - com).norm(), 1e-5);
  EXPECT_LT((E(out.vrp) - com).norm(), 1e-5);
  EXPECT_NEAR(out.dcm_time_constant, std::sqrt(com.z() / 9.81), 1e-6);
  EXPECT_LT(E(out.cam).norm(), 1e-9);
  EXPECT_TRUE(out.com_force_used);
  EXPECT_EQ(out.soles_in_contact, 2);
  EXPECT_EQ(out.source, EstimateSource::kEstimated);
  // Orientation passes through from the IMU.
  EXPECT_NEAR(out.base_orientation.w, truth.base_orientation.w, 1e-12);
  EXPECT_NEAR(out.base_orientation.y, truth.base_orientation.y, 1e-12);
}

TEST_F(StateEstimatorTest, NotValidUntilBothSolesHaveTouched) {
  StateEstimator est(robotModel(), shippedConfig());
  EstimateFrame out;
  std::array<double, 4> f = standingForces(robotModel());
  f[1] = 0.0;  // left sole unloaded
  for (int k = 0; k < 10; ++k) {
    est.step(robot_->sensors(k * kT, f), CoMForceFeedback{}, out);
    EXPECT_FALSE(out.valid);
    EXPECT_FALSE(est.initialised());
    EXPECT_TRUE(out.contact[0]);
    EXPECT_FALSE(out.contact[1]);
  }
  f[1] = f[0];
  est.step(robot_->sensors(10 * kT, f), CoMForceFeedback{}, out);
  EXPECT_TRUE(out.valid);
  EXPECT_LT((E(out.base_position) - robot_->standingBasePosition()).norm(), 1e-5);
  // Initialised once, it stays valid through single support.
  f[1] = 0.0;
  est.step(robot_->sensors(11 * kT, f), CoMForceFeedback{}, out);
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(out.soles_in_contact, 1);
}

// The base moves sinusoidally (position and pitch) while both soles stay on the ground.
TEST_F(StateEstimatorTest, SinusoidalBaseIsTrackedByKinematicsAndFilter) {
  const model::Model& m = robotModel();
  const Eigen::Vector3d p0 = robot_->standingBasePosition();
  const Eigen::Vector3d A(0.02, 0.01, 0.015);  // [m]
  const double w = 2 * M_PI * 1.0;             // [rad/s]
  const double pitch_amp = 0.05, wp = 2 * M_PI * 0.7;
  auto motion = [&](double t) {
    BaseMotion b;
    b.p = p0 + A * std::sin(w * t);
    b.pd = A * w * std::cos(w * t);
    b.pdd = -A * w * w * std::sin(w * t);
    b.pitch = pitch_amp * std::sin(wp * t);
    b.pitch_rate = pitch_amp * wp * std::cos(wp * t);
    return b;
  };
  auto comAcceleration = [&](double t) {  // central difference of the true CoM velocity
    const double h = 1e-4;
    robot_->set(motion(t + h));
    const Eigen::Vector3d v1 = robot_->comVelocity();
    robot_->set(motion(t - h));
    const Eigen::Vector3d v0 = robot_->comVelocity();
    return Eigen::Vector3d((v1 - v0) / (2 * h));
  };

  double max_com_feedforward = 0;
  for (const bool feedforward : {true, false}) {
    StateEstimator est(m, shippedConfig());
    EstimateFrame out;
    double max_com_excursion = 0;
    Eigen::Vector3d com0 = Eigen::Vector3d::Zero();
    double max_kin_p = 0, max_kin_v = 0, max_p = 0, max_v = 0, max_com_meas = 0, max_com = 0, max_com_v = 0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * kT;
      const Eigen::Vector3d a_c = comAcceleration(t);
      robot_->set(motion(t));
      const TruthFrame truth = robot_->truth();
      const CoMForceFeedback f = feedforward ? forceFor(a_c) : CoMForceFeedback{};
      est.step(robot_->sensors(t, standingForces(m)), f, out);
      ASSERT_TRUE(out.valid);
      if (k == 0) com0 = E(truth.com);
      max_com_excursion = std::max(max_com_excursion, (E(truth.com) - com0).norm());
      max_kin_p = std::max(max_kin_p, (E(out.base_position_kinematic) - E(truth.base_position)).norm());
      max_kin_v =
          std::max(max_kin_v, (E(out.base_velocity_kinematic) - E(truth.base_linear_velocity)).norm());
      max_p = std::max(max_p, (E(out.base_position) - E(truth.base_position)).norm());
      max_v = std::max(max_v, (E(out.base_linear_velocity) - E(truth.base_linear_velocity)).norm());
      max_com_meas = std::max(max_com_meas, (E(out.com_measured) - E(truth.com)).norm());
      max_com = std::max(max_com, (E(out.com) - E(truth.com)).norm());
      max_com_v = std::max(max_com_v, (E(out.com_velocity) - E(truth.com_velocity)).norm());
    }
    SCOPED_TRACE(feedforward ? "with controller force" : "without controller force");
    std::printf("%s: kin %.3g %.3g, base %.3g m %.3g m/s, com meas %.3g, com %.3g m %.3g m/s\n",
                feedforward ? "feedforward" : "no feedforward", max_kin_p, max_kin_v, max_p, max_v,
                max_com_meas, max_com, max_com_v);
    // Exact sensors: the leg kinematics reproduce the base to the IK precision.
    EXPECT_LT(max_kin_p, 1e-6);
    EXPECT_LT(max_kin_v, 1e-6);
    // The filter follows within 1 mm (trapezoidal integration of an exact IMU + corrections).
    EXPECT_LT(max_p, 1e-3);
    EXPECT_LT(max_v, 5e-3);
    EXPECT_LT(max_com_meas, 1e-3);
    if (feedforward) {
      // eq. (23)-(24) with the true CoM acceleration: the observer tracks the 1 Hz motion closely.
      EXPECT_LT(max_com, 1e-3);
      EXPECT_LT(max_com_v, 1e-2);
      max_com_feedforward = max_com;
    } else {
      // Without it, eq. (23)-(24) filter the measurement: x̂/x_meas = (K_d s/(s + K_d) + K_p)/(s + K_p), an
      // error gain |s^2 / ((s + K_d)(s + K_p))| at s = jω applied to the CoM excursion.
      const double kd = shippedConfig().observer_kd, kp = shippedConfig().observer_kp;
      const double gain = w * w / (std::hypot(w, kd) * std::hypot(w, kp));
      EXPECT_GT(max_com, 0.5 * gain * max_com_excursion);
      EXPECT_LT(max_com, 1.2 * gain * max_com_excursion);
      EXPECT_GT(max_com, 5.0 * max_com_feedforward);
    }
  }
}

TEST_F(StateEstimatorTest, ControllerForceGivesTheCoMAccelerationAndTheVrp) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  EstimateFrame out;
  const auto forces = standingForces(m);
  est.step(robot_->sensors(0.0, forces), CoMForceFeedback{}, out);
  ASSERT_TRUE(out.valid);
  EXPECT_FALSE(out.com_force_used);
  EXPECT_LT(E(out.com_acceleration).norm(), 1e-12);

  // Only the support against gravity: (f + m g)/m = 0.
  const CoMForceFeedback support{true, {0.0, 0.0, m.total_mass * 9.81}};
  est.step(robot_->sensors(kT, forces), support, out);
  EXPECT_TRUE(out.com_force_used);
  EXPECT_LT(E(out.com_acceleration).norm(), 1e-12);

  // A forward push: the observer integrates it, eq. (23) settles at ẋ = a/K_d against a still measurement,
  // eq. (24) at x - x_meas = ẋ/K_p.
  const Eigen::Vector3d a(0.5, 0.0, 0.0);
  const CoMForceFeedback push = forceFor(a);
  for (int k = 2; k < 1000; ++k) est.step(robot_->sensors(k * kT, forces), push, out);
  EXPECT_NEAR(out.com_acceleration.x, 0.5, 1e-12);
  const double kd = shippedConfig().observer_kd, kp = shippedConfig().observer_kp;
  EXPECT_NEAR(out.com_velocity.x, a.x() / kd, 1e-3 * a.x() / kd);
  EXPECT_NEAR(out.com.x - out.com_measured.x, a.x() / kd / kp, 2e-2 * a.x() / kd / kp);
  const double b = out.dcm_time_constant;
  EXPECT_NEAR(out.vrp.x, out.com.x - b * b * 0.5, 1e-12);
  EXPECT_NEAR(out.dcm.x, out.com.x + b * out.com_velocity.x, 1e-12);
  EXPECT_NEAR(out.vrp.z, out.com.z, 1e-12);
}

// observer_acceleration: contact_sensors: eq. (23) takes the measured contact forces (turned to the world
// by the kinematics), whatever the controller says it commanded.
TEST_F(StateEstimatorTest, ContactSensorsGiveTheCoMAccelerationWhenConfigured) {
  const model::Model& m = robotModel();
  EstimatorConfig c = shippedConfig();
  ASSERT_EQ(c.observer_acceleration, EstimatorConfig::ComAcceleration::kController) << "the paper's, shipped";
  c.observer_acceleration = EstimatorConfig::ComAcceleration::kContactSensors;
  StateEstimator est(m, c);
  EstimateFrame out;
  const auto forces = standingForces(m);
  const CoMForceFeedback claimed_push = forceFor(Eigen::Vector3d(2.0, 0.0, 0.0));
  est.step(robot_->sensors(0.0, forces), claimed_push, out);
  ASSERT_TRUE(out.valid);
  // The soles measure only the support: no acceleration, though the controller claims a push.
  est.step(robot_->sensors(kT, forces), claimed_push, out);
  EXPECT_TRUE(out.com_force_used);
  EXPECT_LT(E(out.com_acceleration).norm(), 1e-6);
  // The soles (flat, axes along the world's) measure a forward push of m a.
  const double a = 0.5;
  SensorFrame pushed = robot_->sensors(2 * kT, forces);
  pushed.contact_force[0].x += 0.5 * m.total_mass * a;
  pushed.contact_force[1].x += 0.5 * m.total_mass * a;
  est.step(pushed, CoMForceFeedback{}, out);
  EXPECT_NEAR(out.com_acceleration.x, a, 1e-6);
  EXPECT_NEAR(out.com_acceleration.z, 0.0, 1e-6);
}

TEST_F(StateEstimatorTest, ConfiguredComHeightSetsTheDcmTimeConstant) {
  EstimatorConfig c = shippedConfig();
  c.com_height = 0.8;
  StateEstimator est(robotModel(), c);
  EstimateFrame out;
  est.step(robot_->sensors(0.0, standingForces(robotModel())), CoMForceFeedback{}, out);
  EXPECT_NEAR(out.dcm_time_constant * out.dcm_time_constant * 9.81, 0.8, 1e-12);
}

// Single support: the left foot lifts, moves 10 cm forward and touches down again; the base keeps being
// tracked from the right foot and the left sole is re-anchored where it landed.
TEST_F(StateEstimatorTest, SoleIsReanchoredWhereItTouchesDown) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  EstimateFrame out;
  const Eigen::Vector3d p0 = robot_->standingBasePosition();
  const Eigen::Isometry3d left0 = robot_->soleTarget(1);
  std::array<double, 4> f = standingForces(m);
  double max_err = 0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * kT;
    BaseMotion b;
    const double s = std::sin(2 * M_PI * 0.5 * t);
    b.p = p0 + Eigen::Vector3d(0.02 * s, -0.03 * s, 0.0);
    b.pd = Eigen::Vector3d(0.02, -0.03, 0.0) * M_PI * std::cos(2 * M_PI * 0.5 * t);
    b.pdd = -Eigen::Vector3d(0.02, -0.03, 0.0) * M_PI * M_PI * s;
    // 0.3-0.8 s: left foot in the air, rising 4 cm and moving forward 10 cm; down at 0.8 s.
    Eigen::Isometry3d left = left0;
    if (t >= 0.3) {
      const double u = std::min((t - 0.3) / 0.5, 1.0);
      left.translation() += Eigen::Vector3d(0.10 * u, 0.0, 0.04 * std::sin(M_PI * u));
    }
    robot_->soleTarget(1) = left;
    f[0] = t >= 0.3 && t < 0.8 ? m.total_mass * 9.81 : 0.5 * m.total_mass * 9.81;
    f[1] = t >= 0.3 && t < 0.8 ? 0.0 : 0.5 * m.total_mass * 9.81;
    robot_->set(b);
    est.step(robot_->sensors(t, f), CoMForceFeedback{}, out);
    ASSERT_TRUE(out.valid);
    max_err = std::max(max_err, (E(out.base_position) - robot_->q().head<3>()).norm());
    if (t >= 0.3 && t < 0.8) {
      EXPECT_FALSE(out.contact[1]) << "t " << t;
    }
  }
  EXPECT_LT(max_err, 1e-3);
  const Eigen::Vector3d landed = left0.translation() + Eigen::Vector3d(0.10, 0.0, 0.0);
  EXPECT_LT((est.soleAnchor(1) - landed).norm(), 1e-3);
  EXPECT_LT((est.soleAnchor(0) - robot_->solePosition(0)).norm(), 1e-5);  // never lifted
}

// Both heels lift: each sole rolls 0.2 rad about its toe edge, where the centre of pressure sits, while
// the base rises. The sole point under the CoP is the stationary one.
TEST_F(StateEstimatorTest, SolesRollingAboutTheirToeEdgeAreTracked) {
  const model::Model& m = robotModel();
  const Eigen::Vector3d p0 = robot_->standingBasePosition();
  const double T = 1.0, theta_max = 0.2, half_length = shippedConfig().sole_half_length;
  std::array<Eigen::Isometry3d, 2> sole0 = {robot_->soleTarget(0), robot_->soleTarget(1)};
  for (const bool cop_sensed : {true, false}) {
    StateEstimator est(m, shippedConfig());
    EstimateFrame out;
    double max_kin = 0, max_kin_v = 0, max_p = 0;
    for (int k = 0; k < 1500; ++k) {
      const double t = k * kT;
      const double c = std::min(t / T, 1.0);
      const double u = 0.5 * (1 - std::cos(M_PI * c)), du = t < T ? 0.5 * M_PI / T * std::sin(M_PI * c) : 0.0;
      const double ddu = t < T ? 0.5 * M_PI * M_PI / (T * T) * std::cos(M_PI * c) : 0.0;
      for (int i = 0; i < 2; ++i) {
        const Eigen::Isometry3d& S0 = sole0[static_cast<std::size_t>(i)];
        const Eigen::Vector3d edge = S0 * Eigen::Vector3d(half_length, 0, 0);
        const Eigen::Matrix3d Ry =
            Eigen::AngleAxisd(theta_max * u, Eigen::Vector3d::UnitY()).toRotationMatrix();
        Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
        S.linear() = Ry * S0.linear();
        S.translation() = edge + Ry * (S0.translation() - edge);
        robot_->soleTarget(i) = S;
        const Eigen::Vector3d w = Eigen::Vector3d::UnitY() * theta_max * du;
        robot_->soleTwist(i) << w.cross(S.translation() - edge), w;
        robot_->soleCop(i) = cop_sensed ? Eigen::Vector2d(half_length, 0.0) : Eigen::Vector2d::Zero();
      }
      BaseMotion b;
      const Eigen::Vector3d rise(0.01, 0.0, 0.02);
      b.p = p0 + rise * u;
      b.pd = rise * du;
      b.pdd = rise * ddu;
      robot_->set(b);
      est.step(robot_->sensors(t, standingForces(m)), CoMForceFeedback{}, out);
      ASSERT_TRUE(out.valid);
      const Eigen::Vector3d p_true = robot_->q().head<3>(), v_true = robot_->v().head<3>();
      max_kin = std::max(max_kin, (E(out.base_position_kinematic) - p_true).norm());
      max_kin_v = std::max(max_kin_v, (E(out.base_velocity_kinematic) - v_true).norm());
      max_p = std::max(max_p, (E(out.base_position) - p_true).norm());
    }
    SCOPED_TRACE(cop_sensed ? "CoP at the toe edge" : "no torque sensed (CoP at the sole centre)");
    if (cop_sensed) {
      EXPECT_LT(max_kin, 1e-6);
      EXPECT_LT(max_kin_v, 1e-6);
      EXPECT_LT(max_p, 1e-3);
    } else {
      // Assuming the sole centre stationary misses the ~2 cm the centre rose by.
      EXPECT_GT(max_kin, 0.01);
    }
  }
}

TEST_F(StateEstimatorTest, YawAlignmentPutsTheFeetAlongX) {
  robot_->yawWhole(0.5);  // the IMU reports a heading of 0.5 rad, as an uncalibrated yaw would
  EstimatorConfig c = shippedConfig();
  c.align_yaw_to_feet = true;
  StateEstimator est(robotModel(), c);
  EstimateFrame out;
  est.step(robot_->sensors(0.0, standingForces(robotModel())), CoMForceFeedback{}, out);
  ASSERT_TRUE(out.valid);
  EXPECT_LT((E(out.base_position) - robot_->standingBasePosition()).norm(), 1e-5);
  EXPECT_NEAR(est.soleAnchor(0).x(), 0.0, 1e-5);
  EXPECT_NEAR(est.soleAnchor(0).y(), -0.11295, 1e-5);
  const Eigen::Quaterniond qs(robot_->standingQ()[6], robot_->standingQ()[3], robot_->standingQ()[4],
                              robot_->standingQ()[5]);
  const Eigen::Quaterniond qe(out.base_orientation.w, out.base_orientation.x, out.base_orientation.y,
                              out.base_orientation.z);
  EXPECT_LT(qs.angularDistance(qe), 1e-6);

  // Without alignment the world keeps the IMU's heading: the feet lie along the yawed direction.
  StateEstimator plain(robotModel(), shippedConfig());
  plain.step(robot_->sensors(0.0, standingForces(robotModel())), CoMForceFeedback{}, out);
  const Eigen::Vector3d r_to_l = plain.soleAnchor(1) - plain.soleAnchor(0);
  EXPECT_NEAR(std::atan2(-r_to_l.x(), r_to_l.y()), 0.5, 1e-5);
}

TEST_F(StateEstimatorTest, ContactHysteresisDoesNotChatterBetweenThresholds) {
  StateEstimator est(robotModel(), shippedConfig());
  EstimateFrame out;
  const double on = shippedConfig().contacts[2].on_force, off = shippedConfig().contacts[2].off_force;
  const double mid = 0.5 * (on + off);
  const double profile[] = {0, mid, on + 1, mid, off + 0.1, off - 0.1, mid, on + 0.1};
  const bool expected[] = {false, false, true, true, true, false, false, true};
  std::array<double, 4> f = standingForces(robotModel());
  for (int i = 0; i < 8; ++i) {
    f[2] = profile[i];
    est.step(robot_->sensors(i * kT, f), CoMForceFeedback{}, out);
    EXPECT_EQ(out.contact[2], expected[i]) << "step " << i << " force " << profile[i];
    EXPECT_FALSE(out.contact[3]);
    EXPECT_TRUE(out.contact[0]);
  }
}

TEST_F(StateEstimatorTest, TruthModePassesGroundTruthThrough) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  EstimateFrame out;
  BaseMotion b = standing();
  b.pd = Eigen::Vector3d(0.1, 0.0, -0.05);
  robot_->set(b);
  TruthFrame truth = robot_->truth();
  // Truth differs from what the kinematics would say: the estimator must not use its own estimate.
  truth.base_position.x += 0.05;
  truth.com.x += 0.05;
  const double half = 0.5 * m.total_mass * 9.81;
  truth.contact_force_world[0] = {10.0, 0.0, half};
  truth.contact_force_world[1] = {10.0, 0.0, half};
  truth.external_force = {20.0, 0.0, 0.0};
  est.stepFromTruth(robot_->sensors(0.0, standingForces(m)), truth, out);
  ASSERT_TRUE(out.valid);
  EXPECT_EQ(out.source, EstimateSource::kTruth);
  EXPECT_DOUBLE_EQ(out.base_position.x, truth.base_position.x);
  EXPECT_DOUBLE_EQ(out.com.x, truth.com.x);
  EXPECT_DOUBLE_EQ(out.com_velocity.x, truth.com_velocity.x);
  EXPECT_DOUBLE_EQ(out.base_linear_velocity.z, truth.base_linear_velocity.z);
  // CoM acceleration from the true forces: (Σ f + f_ext)/m + g.
  EXPECT_NEAR(out.com_acceleration.x, 40.0 / m.total_mass, 1e-12);
  EXPECT_NEAR(out.com_acceleration.z, 0.0, 1e-9);
  const double b_expected = std::sqrt((truth.com.z - 0.0) / 9.81);  // soles at z = 0 in the truth
  EXPECT_NEAR(out.dcm_time_constant, b_expected, 1e-5);
  EXPECT_NEAR(out.dcm.x, truth.com.x + out.dcm_time_constant * truth.com_velocity.x, 1e-12);
  EXPECT_NEAR(out.vrp.x, truth.com.x - out.dcm_time_constant * out.dcm_time_constant * out.com_acceleration.x,
              1e-12);
  // CAM = angular part of A_G v for the true state (translation-invariant, so the shift above is harmless).
  model::Data d(m);
  model::forwardKinematics(m, d, robot_->q());
  model::computeCentroidalMap(m, d);
  const Eigen::Vector3d cam = (d.Ag * robot_->v()).tail<3>();
  EXPECT_GT(cam.norm(), 0.1);
  EXPECT_LT((E(out.cam) - cam).norm(), 1e-9);

  // A non-finite truth is rejected without touching the last estimate.
  truth.com.y = std::nan("");
  EstimateFrame bad;
  est.stepFromTruth(robot_->sensors(kT, standingForces(m)), truth, bad);
  EXPECT_FALSE(bad.valid);
  EXPECT_EQ(bad.fault, InputFault::kTruth);
  EXPECT_DOUBLE_EQ(bad.com.x, out.com.x);
}

TEST_F(StateEstimatorTest, TruthModeWithoutTheTruthOfTheTickIsNoEstimate) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  robot_->set(standing());
  const SensorFrame frame = robot_->sensors(0.25, standingForces(m));
  const TruthFrame truth = robot_->truth();
  EstimateFrame out;
  out.valid = true;
  out.com.x = 7.0;
  estimateFromTruth(est, frame, nullptr, false, out);  // none arrived yet: empty, of the frame's time
  EXPECT_FALSE(out.valid);
  EXPECT_EQ(out.time, 0.25);
  EXPECT_EQ(out.com.x, 0.0);
  estimateFromTruth(est, frame, &truth, false, out);  // another tick's truth: computed, not valid
  EXPECT_FALSE(out.valid);
  EXPECT_DOUBLE_EQ(out.com.x, truth.com.x);
  estimateFromTruth(est, frame, &truth, true, out);
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(out.source, EstimateSource::kTruth);
}

TEST_F(StateEstimatorTest, CamOfAPitchingRobotMatchesTheCentroidalMap) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  EstimateFrame out;
  BaseMotion b = standing();
  est.step(robot_->sensors(0.0, standingForces(m)), CoMForceFeedback{}, out);
  b.pitch_rate = 0.3;
  robot_->set(b);
  est.step(robot_->sensors(kT, standingForces(m)), CoMForceFeedback{}, out);
  model::Data d(m);
  model::forwardKinematics(m, d, robot_->q());
  model::computeCentroidalMap(m, d);
  const Eigen::Vector3d cam = (d.Ag * robot_->v()).tail<3>();
  EXPECT_GT(cam.norm(), 1.0);  // a whole-body pitch rate of 0.3 rad/s is not a small momentum
  EXPECT_LT((E(out.cam) - cam).norm(), 1e-9 * cam.norm() + 1e-6);
}

TEST_F(StateEstimatorTest, BadInputIsRejectedAndNamed) {
  const model::Model& m = robotModel();
  StateEstimator est(m, shippedConfig());
  EstimateFrame out, bad;
  est.step(robot_->sensors(0.0, standingForces(m)), CoMForceFeedback{}, out);
  ASSERT_TRUE(out.valid);
  SensorFrame s = robot_->sensors(kT, standingForces(m));
  s.q[4] = std::nan("");
  est.step(s, CoMForceFeedback{}, bad);
  EXPECT_FALSE(bad.valid);
  EXPECT_EQ(bad.fault, InputFault::kJointPosition);
  EXPECT_EQ(bad.fault_index, 4u);
  EXPECT_DOUBLE_EQ(bad.base_position.x, out.base_position.x);
  s = robot_->sensors(kT, standingForces(m));
  s.imu_orientation.w = 2.0;
  est.step(s, CoMForceFeedback{}, bad);
  EXPECT_EQ(bad.fault, InputFault::kImuOrientation);
  s = robot_->sensors(kT, standingForces(m));
  s.num_joints = 26;
  est.step(s, CoMForceFeedback{}, bad);
  EXPECT_EQ(bad.fault, InputFault::kJointCount);
  s = robot_->sensors(kT, standingForces(m));
  s.contact_force[3].z = INFINITY;
  est.step(s, CoMForceFeedback{}, bad);
  EXPECT_EQ(bad.fault, InputFault::kContactForce);
  EXPECT_EQ(bad.fault_index, 3u);
  // A good sample afterwards continues from the state before the faults.
  est.step(robot_->sensors(kT, standingForces(m)), CoMForceFeedback{}, out);
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(out.fault, InputFault::kNone);
  EXPECT_LT((E(out.base_position) - robot_->standingBasePosition()).norm(), 1e-5);
}

TEST(StateEstimatorModel, RejectsAModelWithoutSoles) {
  const std::string urdf = R"(<robot name="box"><link name="base"><inertial><mass value="1"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>)";
  const model::Model m = model::loadModelFromUrdfString(urdf);
  EXPECT_THROW(StateEstimator(m, EstimatorConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace toro::estimation
