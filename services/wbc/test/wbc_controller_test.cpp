// wbc controller tests on the real robot (common/robot/toro.urdf) at postures solved by toro_posture.
#include <gtest/gtest.h>

#include <toro/core/robot_layout.hpp>

#include <cmath>
#include <string>

#include "wbc_test_support.hpp"

namespace toro::wbc {
namespace {

using test::restInput;
using test::scenarioConfig;
using test::toroModel;

constexpr double kG = 9.81;

// Wrench of contact c in its sole frame (feet) or the world (hands).
struct FootWrench {
  Eigen::Vector3d f, tau;
};
FootWrench inSoleFrame(const WholeBodyController& wbc, const WbcOutput& out, int c) {
  const Eigen::Matrix3d R =
      wbc.data().frame_pose[static_cast<std::size_t>(toroModel().frameId(kContactFrames[c]))].linear();
  return {R.transpose() * out.contact_wrenches[c].head<3>(),
          R.transpose() * out.contact_wrenches[c].tail<3>()};
}

// Foot constraints of the QP (friction pyramid, unilateral, CoP, yaw) checked from the solution.
void expectFootConstraints(const WholeBodyController& wbc, const WbcOutput& out, int c, double tol = 1e-6) {
  const FootContactConfig& cfg = wbc.config().feet;
  const FootWrench w = inSoleFrame(wbc, out, c);
  const double fz = w.f.z();
  EXPECT_GE(fz, out.contact_ramp[c] * cfg.min_normal_force - tol) << "contact " << c;
  EXPECT_LE(fz, out.contact_ramp[c] * cfg.max_normal_force + tol) << "contact " << c;
  const double mu = cfg.friction / std::sqrt(2.0);
  EXPECT_LE(std::abs(w.f.x()), mu * fz + tol) << "contact " << c;
  EXPECT_LE(std::abs(w.f.y()), mu * fz + tol) << "contact " << c;
  ASSERT_GT(fz, 0.0);
  const double cop_x = -w.tau.y() / fz, cop_y = w.tau.x() / fz;
  EXPECT_LE(std::abs(cop_x), 0.5 * cfg.sole_length - cfg.cop_margin + 1e-6) << "contact " << c;
  EXPECT_LE(std::abs(cop_y), 0.5 * cfg.sole_width - cfg.cop_margin + 1e-6) << "contact " << c;
  EXPECT_LE(std::abs(w.tau.z()), cfg.yaw_torque_coefficient * fz + tol) << "contact " << c;
}

void expectTorqueLimits(const WholeBodyController& wbc, const WbcOutput& out) {
  const Eigen::VectorXd& lim = wbc.torqueLimits();
  for (int j = 0; j < toroModel().njoints; ++j) {
    EXPECT_LE(std::abs(out.tau[j]), lim[j] + 1e-9) << toroModel().joint_names[static_cast<std::size_t>(j)];
    // 75 % of the URDF effort eq. (22).
    EXPECT_NEAR(lim[j], 0.75 * toroModel().effort_limit[j], 1e-12);
  }
}

// Residual of the static equilibrium in the model's own coordinates: g(q) − Sᵀτ − Σ J_iᵀ w_i (nv),
// computed independently of the controller's CoM-coordinate transformation.
Eigen::VectorXd staticResidual(const Eigen::VectorXd& q, const WbcOutput& out) {
  const model::Model& m = toroModel();
  model::Data d(m);
  model::forwardKinematics(m, d, q);
  Eigen::VectorXd r = model::computeGeneralizedGravity(m, d);
  r.tail(m.njoints) -= out.tau;
  Eigen::MatrixXd J(6, m.nv);
  for (int c = 0; c < kContactCount; ++c) {
    model::frameJacobian(m, d, m.frameId(kContactFrames[c]), J);
    r -= J.transpose() * out.contact_wrenches[c];
  }
  return r;
}

TEST(WbcChains, ContactChainsAreTheLimbJoints) {
  const model::Model& m = toroModel();
  WholeBodyController wbc(m, scenarioConfig("stand"));
  auto names = [&](int c) {
    std::vector<std::string> out;
    for (int j : wbc.chainJoints(c)) out.push_back(m.joint_names[static_cast<std::size_t>(j)]);
    return out;
  };
  EXPECT_EQ(names(kRightSole), (std::vector<std::string>{"r_hip_roll", "r_hip_pitch", "r_hip_yaw", "r_knee",
                                                         "r_ankle_roll", "r_ankle_pitch"}));
  EXPECT_EQ(names(kLeftHand),
            (std::vector<std::string>{"l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow",
                                      "l_wrist_yaw", "l_wrist_roll"}));
  EXPECT_EQ(wbc.chainJoints(kLeftSole).size(), 6u);
  EXPECT_EQ(wbc.chainJoints(kRightHand).size(), 6u);
}

// (a) At rest with the CoM on its target: the contacts carry the weight, the joint rows balance.
TEST(WbcStanding, AtRestTheFeetCarryTheWeightInStaticEquilibrium) {
  const model::Model& m = toroModel();
  const Eigen::VectorXd& q = test::standingConfiguration();
  WholeBodyController wbc(m, scenarioConfig("stand"));
  const WbcInput in = restInput(m, q, false);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_EQ(out.qp_status, qp::QpStatus::kOptimal);
  EXPECT_TRUE(out.qp_run);

  const double weight = m.total_mass * kG;
  model::Vector6d expected = model::Vector6d::Zero();
  expected[2] = weight;
  EXPECT_LT((out.com_wrench_desired - expected).norm(), 1e-6 * weight) << out.com_wrench_desired.transpose();
  EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).head<3>().norm(), 1e-3 * weight)
      << out.com_wrench_achieved.transpose();
  EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).tail<3>().norm(), 0.05);

  // Feet only; the hands carry nothing.
  EXPECT_TRUE(out.contact_in_qp[kRightSole] && out.contact_in_qp[kLeftSole]);
  EXPECT_FALSE(out.contact_in_qp[kRightHand] || out.contact_in_qp[kLeftHand]);
  EXPECT_EQ(out.contact_wrenches[kRightHand].norm(), 0.0);
  const double fr = inSoleFrame(wbc, out, kRightSole).f.z(), fl = inSoleFrame(wbc, out, kLeftSole).f.z();
  EXPECT_NEAR(fr + fl, weight, 1e-3 * weight);
  EXPECT_NEAR(fr, fl, 0.2 * weight);  // the CoM is between the feet
  expectFootConstraints(wbc, out, kRightSole);
  expectFootConstraints(wbc, out, kLeftSole);
  expectTorqueLimits(wbc, out);

  // Joint rows: τ + (J_q)ᵀ w − g_q ≈ 0 (the static robot stays still); base rows: ≈ the wrench error.
  const Eigen::VectorXd r = staticResidual(q, out);
  EXPECT_LT(r.tail(m.njoints).cwiseAbs().maxCoeff(), 0.05) << r.transpose();
  EXPECT_LT(r.head<3>().norm(), 1e-3 * weight);
  // The legs do the work: the knees carry a real load.
  EXPECT_GT(std::abs(out.tau[m.jointId("r_knee")]), 5.0);
}

TEST(WbcStanding, LinearFeedforwardGivesTheSameStaticSolution) {
  const model::Model& m = toroModel();
  WbcConfig cfg = scenarioConfig("stand");
  cfg.feedforward = FeedforwardMode::kLinear;
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  in.com_acceleration_cmd = Eigen::Vector3d(0.5, 0.0, 0.0);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_NEAR(out.feedforward_wrench[0], m.total_mass * 0.5, 1e-9);
  EXPECT_NEAR(out.com_wrench_desired[0], m.total_mass * 0.5, 1e-9);
  EXPECT_EQ(out.tau_feedforward.norm(), 0.0);
  EXPECT_NEAR(out.com_wrench_achieved[0], m.total_mass * 0.5, 1.0);
}

TEST(WbcStanding, FullFeedforwardOfACommandedCoMAccelerationIsMassTimesAcceleration) {
  const model::Model& m = toroModel();
  WholeBodyController wbc(m, scenarioConfig("stand"));
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  in.com_acceleration_cmd = Eigen::Vector3d(-0.8, 0.3, 0.2);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  // M_c's CoM block is m I and decoupled; ν = 0 so C_c ν^cmd = 0.
  EXPECT_LT((out.feedforward_wrench.head<3>() - m.total_mass * in.com_acceleration_cmd).norm(), 1e-6);
  EXPECT_LT(out.feedforward_wrench.tail<3>().norm(), 1e-6);
  EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).head<3>().norm(), 1.0);
}

// Full feedforward eq. (6)/eq. (7) with Coriolis terms: with the command equal to the current motion
// (ν^cmd = T v, no impedance error) and the wrench achieved, the robot's forward dynamics under τ and
// the contact wrenches must give the commanded CoM-coordinate acceleration (ẍ_c^cmd, ω̇_b = 0, q̈ = 0).
// This checks T, M_c, C_c and the Ad/J' split against the model's own ABA-free forward dynamics.
TEST(WbcStanding, FullFeedforwardReproducesTheCommandedAccelerationInMotion) {
  const model::Model& m = toroModel();
  WbcConfig cfg = scenarioConfig("stand");
  cfg.regularization = 1e-8;  // the identity holds when Ad^T w equals w_des exactly
  WholeBodyController wbc(m, cfg);
  const Eigen::VectorXd& q = test::standingConfiguration();
  WbcInput in = restInput(m, q, false);
  for (int i = 0; i < m.nv; ++i) in.v[i] = 0.3 * std::sin(1.7 * i + 0.4);  // a generic motion
  in.v.head<3>() *= 0.2;
  model::Data d(m);
  model::forwardKinematics(m, d, q, in.v);
  model::centerOfMass(m, d);
  in.com_velocity_cmd = d.com_velocity;
  in.waist_angular_velocity_cmd = in.v.segment<3>(3);
  in.joint_velocity_cmd = in.v.tail(m.njoints);
  in.com_acceleration_cmd = Eigen::Vector3d(0.4, -0.2, 0.3);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  ASSERT_LT((out.com_wrench_achieved - out.com_wrench_desired).norm(), 1e-3);
  EXPECT_GT(out.tau_feedforward.norm(), 0.1);  // the Coriolis feedforward is really there

  // v̇ = M⁻¹ (Sᵀτ + Σ J_iᵀ w_i − h).
  model::crba(m, d);
  model::nonLinearEffects(m, d);
  Eigen::VectorXd tau_gen = Eigen::VectorXd::Zero(m.nv);
  tau_gen.tail(m.njoints) = out.tau;
  Eigen::MatrixXd J(6, m.nv);
  for (int c = 0; c < kContactCount; ++c) {
    model::frameJacobian(m, d, m.frameId(kContactFrames[c]), J);
    tau_gen += J.transpose() * out.contact_wrenches[c];
  }
  const Eigen::VectorXd a = model::forwardDynamics(m, d, tau_gen);
  model::computeCentroidalMap(m, d);
  model::computeCentroidalMapTimeVariation(m, d);
  const Eigen::Vector3d com_acc = (d.Ag * a + d.dAg_v).head<3>() / m.total_mass;
  EXPECT_LT((com_acc - in.com_acceleration_cmd).norm(), 1e-4) << com_acc.transpose();
  EXPECT_LT(a.segment<3>(3).norm(), 1e-3) << a.segment<3>(3).transpose();                     // ω̇_b
  EXPECT_LT(a.tail(m.njoints).cwiseAbs().maxCoeff(), 1e-2) << a.tail(m.njoints).transpose();  // q̈
}

// (b) CoM displaced from its command: restoring impedance force K Δx + D Δẋ, masked axes give zero.
TEST(WbcImpedance, DisplacedCoMGivesARestoringForceAndMaskedAxesNone) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("stand");
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  const Eigen::Vector3d dx(0.01, -0.01, 0.015), dv(0.05, -0.02, -0.02);
  in.com_position_cmd -= dx;  // the CoM sits dx ahead of its command
  in.com_velocity_cmd = -dv;  // and moves dv faster
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  const Eigen::Vector3d expected_imp = cfg.com_stiffness.cwiseProduct(dx) + cfg.com_damping.cwiseProduct(dv);
  EXPECT_LT((out.impedance_wrench.head<3>() - expected_imp).norm(), 1e-9);
  // Desired: the contacts push the CoM back (opposite signs to dx on x and y), weight on z.
  const Eigen::Vector3d desired = out.com_wrench_desired.head<3>();
  EXPECT_NEAR(desired.x(), -expected_imp.x(), 1e-6);
  EXPECT_LT(desired.x(), -30.0);
  EXPECT_GT(desired.y(), 10.0);
  EXPECT_NEAR(desired.z(), m.total_mass * kG - expected_imp.z(), 1e-6);
  EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).head<3>().norm(), 1.0);

  // Mask x (push phase): no impedance force along x, y and z unchanged.
  in.com_impedance_mask = {false, true, true};
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_EQ(out.impedance_wrench.x(), 0.0);
  EXPECT_NEAR(out.com_wrench_desired.x(), 0.0, 1e-9);
  EXPECT_NEAR(out.impedance_wrench.y(), expected_imp.y(), 1e-9);
  EXPECT_NEAR(out.impedance_wrench.z(), expected_imp.z(), 1e-9);
  in.com_impedance_mask = {false, false, false};
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_EQ(out.impedance_wrench.head<3>().norm(), 0.0);
}

TEST(WbcImpedance, WaistOrientationErrorGivesARestoringTorque) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("stand");
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  const double theta = 0.05;
  const Eigen::Quaterniond qb = in.waist_orientation_cmd;
  // Command rotated by −θ about the base's y axis: the base is θ ahead of its command.
  in.waist_orientation_cmd = qb * Eigen::Quaterniond(Eigen::AngleAxisd(-theta, Eigen::Vector3d::UnitY()));
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  const Eigen::Vector3d axis_world = qb * Eigen::Vector3d::UnitY();
  const Eigen::Vector3d expected = cfg.waist_stiffness.cwiseProduct(std::sin(theta) * axis_world);
  EXPECT_LT((out.impedance_wrench.tail<3>() - expected).norm(), 1e-9) << out.impedance_wrench.transpose();
  // Restoring: the desired moment opposes the error.
  EXPECT_LT(out.com_wrench_desired.tail<3>().dot(axis_world),
            -0.9 * cfg.waist_stiffness.y() * std::sin(theta));
  // The opposite sign of the quaternion is the same rotation.
  in.waist_orientation_cmd.coeffs() = -in.waist_orientation_cmd.coeffs();
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_LT((out.impedance_wrench.tail<3>() - expected).norm(), 1e-9);
  // Damping on the base angular velocity error.
  in.waist_orientation_cmd = qb;
  in.waist_angular_velocity_cmd = Eigen::Vector3d(0.0, 0.0, 0.2);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_NEAR(out.impedance_wrench[5], -cfg.waist_damping.z() * 0.2, 1e-9);
}

TEST(WbcImpedance, FreeJointsTrackTheirCommandAndContactChainsDoNot) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("stand");
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  const int elbow = m.jointId("r_elbow"), knee = m.jointId("r_knee"), neck = m.jointId("neck_pitch");
  in.joint_position_cmd[elbow] -= 0.1;
  in.joint_position_cmd[knee] -= 0.1;
  in.joint_position_cmd[neck] -= 0.1;
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_NEAR(out.tau_impedance[elbow], wbc.jointStiffness()[elbow] * 0.1, 1e-9);
  EXPECT_NEAR(out.tau_impedance[neck], wbc.jointStiffness()[neck] * 0.1, 1e-9);
  EXPECT_EQ(out.tau_impedance[knee], 0.0);               // the leg is a contact chain
  EXPECT_NEAR(wbc.jointStiffness()[neck], 10.0, 1e-12);  // override from stand.yaml
}

// (c) Four contacts on the wall posture: hand normal forces within [0, f_max], for 1000 N and 50 N.
TEST(WbcWall, HandNormalForcesRespectTheirLimit) {
  const model::Model& m = toroModel();
  const Eigen::VectorXd& q = test::wallConfiguration();
  const WbcInput in = restInput(m, q, true);
  std::array<double, 2> fn_sim{}, fn_hw{};
  for (const std::string name : {"wall", "hardware_like"}) {
    const WbcConfig cfg = scenarioConfig(name);
    WholeBodyController wbc(m, cfg);
    WbcOutput out(m);
    ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk) << name;
    for (int h = 0; h < 2; ++h) {
      const int c = kRightHand + h;
      const Eigen::Vector3d f = out.contact_wrenches[c].head<3>();
      const Eigen::Vector3d n = cfg.hands[h].normal;
      const double fn = n.dot(f);
      EXPECT_GE(fn, -1e-6) << name;
      EXPECT_LE(fn, cfg.hands[h].max_normal_force + 1e-6) << name;
      EXPECT_LE((f - fn * n).norm(), cfg.hands[h].friction * fn + 1e-6) << name;  // inside the pyramid
      EXPECT_EQ(out.contact_wrenches[c].tail<3>().norm(), 0.0);
      (name == "wall" ? fn_sim : fn_hw)[h] = fn;
      EXPECT_NEAR(wbc.normalForceBounds(c)[1], cfg.hands[h].max_normal_force, 1e-12);
    }
    expectFootConstraints(wbc, out, kRightSole);
    expectFootConstraints(wbc, out, kLeftSole);
    expectTorqueLimits(wbc, out);
    if (name == "wall") {
      // CoM 0.25 m ahead of the feet: with 1000 N available the hands hold it, the wrench is achieved.
      EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).norm(), 2.0);
      EXPECT_LT(staticResidual(q, out).tail(m.njoints).cwiseAbs().maxCoeff(), 1.0);
    }
  }
  // The wall posture needs more than 50 N per hand: the 1000 N case uses it, the 50 N case is capped.
  EXPECT_GT(fn_sim[0] + fn_sim[1], 110.0);
  EXPECT_NEAR(fn_hw[0], 50.0, 1e-3);
  EXPECT_NEAR(fn_hw[1], 50.0, 1e-3);
}

// Chair posture (hands on the armrests, which push up): the hands carry part of the weight along +z.
TEST(WbcChair, ArmrestsPushTheHandsUpWithinTheirLimit) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("chair");
  WholeBodyController wbc(m, cfg);
  const Eigen::VectorXd& q = test::chairConfiguration();
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(restInput(m, q, true), out), WbcStepStatus::kOk);
  double up = 0.0;
  for (int h = 0; h < 2; ++h) {
    const Eigen::Vector3d f = out.contact_wrenches[kRightHand + h].head<3>();
    EXPECT_GE(f.z(), -1e-6);
    EXPECT_LE(f.z(), cfg.hands[h].max_normal_force + 1e-6);
    EXPECT_LE(f.head<2>().norm(), cfg.hands[h].friction * f.z() + 1e-6);
    up += f.z();
  }
  // The CoM is 0.2 m behind the feet (no seat in the model of the contacts): the armrests hold it.
  EXPECT_GT(up, 100.0);
  EXPECT_LT((out.com_wrench_achieved - out.com_wrench_desired).norm(), 2.0);
  expectFootConstraints(wbc, out, kRightSole);
  expectFootConstraints(wbc, out, kLeftSole);
  expectTorqueLimits(wbc, out);
}

// (d) Contact ramp: the force bounds go linearly between 0 and full over the ramp time.
TEST(WbcRamp, ForceBoundsRampLinearlyOnActivationAndRelease) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("stand");
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_EQ(wbc.normalForceBounds(kRightHand)[1], 0.0);
  const int ramp_steps = static_cast<int>(std::lround(cfg.contact_ramp_time / cfg.control_period));
  ASSERT_EQ(ramp_steps, 100);
  const double fmax = cfg.hands[0].max_normal_force;
  in.active_contacts[kRightHand] = true;
  for (int k = 1; k <= ramp_steps + 20; ++k) {
    ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk) << k;
    const double s = std::min(1.0, k * cfg.control_period / cfg.contact_ramp_time);
    ASSERT_NEAR(wbc.normalForceBounds(kRightHand)[1], s * fmax, 1e-9) << k;
    ASSERT_NEAR(out.contact_ramp[kRightHand], s, 1e-12);
    ASSERT_LE(cfg.hands[0].normal.dot(out.contact_wrenches[kRightHand].head<3>()), s * fmax + 1e-6);
  }
  // Release: down to 0 over the same time, in the QP until the bound reaches 0.
  in.active_contacts[kRightHand] = false;
  for (int k = 1; k <= ramp_steps; ++k) {
    ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk) << k;
    const double s = std::max(0.0, 1.0 - k * cfg.control_period / cfg.contact_ramp_time);
    ASSERT_NEAR(wbc.normalForceBounds(kRightHand)[1], s * fmax, 1e-9) << k;
    ASSERT_EQ(out.contact_in_qp[kRightHand], k < ramp_steps) << k;
  }
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_FALSE(out.contact_in_qp[kRightHand]);
  EXPECT_EQ(out.contact_wrenches[kRightHand].norm(), 0.0);
  // A sole ramps its unilateral lower bound (f_min) the same way.
  in.active_contacts[kLeftSole] = false;
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_NEAR(wbc.normalForceBounds(kLeftSole)[0], (1.0 - 0.01) * cfg.feet.min_normal_force, 1e-9);
  EXPECT_NEAR(wbc.normalForceBounds(kLeftSole)[1], (1.0 - 0.01) * cfg.feet.max_normal_force, 1e-9);
}

TEST(WbcRamp, ArmJointImpedanceFadesInAsTheHandIsReleased) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("wall");
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::wallConfiguration(), true);
  const int elbow = m.jointId("r_elbow");
  in.joint_position_cmd[elbow] -= 0.1;
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  // Hand in contact: only the null-space part of the arm's impedance (the plain one is faded out).
  EXPECT_LT(std::abs(out.tau_impedance[elbow]), 0.5 * wbc.jointStiffness()[elbow] * 0.1);
  in.active_contacts[kRightHand] = false;
  const double t = wbc.jointStiffness()[elbow] * 0.1;
  for (int k = 1; k <= 50; ++k) ASSERT_NE(wbc.step(in, out), WbcStepStatus::kFailed);
  // Half-way: (1 − s) t plus s times the null-space part (|P t| ≤ |t|).
  EXPECT_NEAR(out.tau_impedance[elbow], 0.5 * t, 0.5 * t + 1e-9);
  EXPECT_GT(out.tau_impedance[elbow], 0.4 * t);
  for (int k = 51; k <= 120; ++k) ASSERT_NE(wbc.step(in, out), WbcStepStatus::kFailed);
  EXPECT_NEAR(out.tau_impedance[elbow], t, 1e-9);  // released: the plain joint impedance alone
}

// A hand in contact leaves three arm motions free: their joint impedance acts in the null space of the
// hand's contact Jacobian. A wrist posture error gives arm torques that no hand force balances
// (J_h Δτ ≈ 0 on the arm joints), and the QP's contact wrenches do not change.
TEST(WbcNullspace, HandChainImpedanceActsOnlyInTheContactNullSpace) {
  const model::Model& m = toroModel();
  const WbcConfig cfg = scenarioConfig("wall");
  WholeBodyController ref(m, cfg), wbc(m, cfg);
  WbcInput in = restInput(m, test::wallConfiguration(), true);
  WbcOutput out_ref(m), out(m);
  ASSERT_EQ(ref.step(in, out_ref), WbcStepStatus::kOk);
  const int wrist = m.jointId("r_wrist_yaw");
  in.joint_position_cmd[wrist] += 0.3;  // the wrist turned 0.3 rad away from its command
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  const auto& chain = wbc.chainJoints(kRightHand);
  ASSERT_EQ(chain.size(), 6u);
  const qp::QpProblem& p = wbc.qpProblem();
  const int col = wbc.contactColumn(kRightHand), row0 = wbc.torqueRowBegin();
  Eigen::Vector3d jh_dtau = Eigen::Vector3d::Zero();
  double dtau_norm = 0;
  for (int j : chain) {
    const double dtau = out.tau[j] - out_ref.tau[j];
    dtau_norm += dtau * dtau;
    // J'ᵀ rows of the torque constraints are −C; the hand's J' block is the transpose of its columns.
    for (int a = 0; a < 3; ++a) jh_dtau[a] += -p.C(row0 + j, col + a) * dtau;
  }
  dtau_norm = std::sqrt(dtau_norm);
  EXPECT_GT(dtau_norm, 0.5) << "the wrist error must give arm torques";
  EXPECT_GT(out.tau[wrist] - out_ref.tau[wrist], 0.0) << "restoring (toward the command)";
  for (int j = 0; j < m.njoints; ++j) ASSERT_EQ(out.torque_saturated[j], 0) << "(22) must not bind here";
  EXPECT_LT(jh_dtau.norm(), 1e-6 * dtau_norm + 1e-9) << "the torques must move no hand force";
  for (int c = 0; c < kContactCount; ++c) {
    EXPECT_LT((out.contact_wrenches[static_cast<std::size_t>(c)] - out_ref.contact_wrenches[static_cast<std::size_t>(c)])
                  .norm(),
              1e-6)
        << "contact " << c;
  }
}

// eq. (22) binding: with 3 % of the effort the legs cannot hold the posture as asked; the QP stays feasible,
// every torque is within its bound and the saturated joints are flagged.
TEST(WbcTorqueLimits, BindingTorqueLimitsAreRespectedAndFlagged) {
  const model::Model& m = toroModel();
  WbcConfig cfg = scenarioConfig("stand");
  cfg.torque_limit_fraction = 0.03;
  WholeBodyController wbc(m, cfg);
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(restInput(m, test::standingConfiguration(), false), out), WbcStepStatus::kOk);
  int flagged = 0;
  for (int j = 0; j < m.njoints; ++j) {
    const double lim = wbc.torqueLimits()[j];
    EXPECT_NEAR(lim, 0.03 * m.effort_limit[j], 1e-12);
    EXPECT_LE(std::abs(out.tau[j]), lim + 1e-9) << m.joint_names[static_cast<std::size_t>(j)];
    if (out.torque_saturated[static_cast<std::size_t>(j)] != 0) {
      ++flagged;
      EXPECT_GT(std::abs(out.tau[j]), lim * (1.0 - 1e-5)) << m.joint_names[static_cast<std::size_t>(j)];
    } else {
      EXPECT_LT(std::abs(out.tau[j]), lim) << m.joint_names[static_cast<std::size_t>(j)];
    }
  }
  EXPECT_GT(flagged, 0);
  // With the full limits nothing saturates at rest.
  WholeBodyController full(m, scenarioConfig("stand"));
  ASSERT_EQ(full.step(restInput(m, test::standingConfiguration(), false), out), WbcStepStatus::kOk);
  for (int j = 0; j < m.njoints; ++j) EXPECT_EQ(out.torque_saturated[static_cast<std::size_t>(j)], 0);
}

TEST(WbcQp, EvenSplitWeightEqualisesTheSoleNormalForces) {
  const model::Model& m = toroModel();
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  // A 0.1 rad roll error of the waist asks for about 50 N m of roll moment, more than the two ankles give
  // within the CoP bounds: the rest comes from a difference of the sole normal forces.
  in.waist_orientation_cmd =
      in.waist_orientation_cmd * Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  auto split = [&](double weight) {
    WbcConfig cfg = scenarioConfig("stand");
    cfg.even_split_weight = weight;
    WholeBodyController wbc(m, cfg);
    WbcOutput out(m);
    EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
    return std::abs(inSoleFrame(wbc, out, kRightSole).f.z() - inSoleFrame(wbc, out, kLeftSole).f.z());
  };
  const double free_split = split(0.0), even_split = split(100.0);
  EXPECT_GT(free_split, 50.0);
  EXPECT_LT(even_split, 0.5 * free_split);
}

TEST(WbcQp, SqueezeWeightRemovesTheInternalSoleForceAndNoCoMWrench) {
  const model::Model& m = toroModel();
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  in.com_acceleration_cmd = Eigen::Vector3d(-2.0, 0.0, 1.0);
  struct Result {
    double squeeze;
    model::Vector6d achieved;
  };
  auto solve = [&](double weight) {
    WbcConfig cfg = scenarioConfig("stand");
    cfg.torque_limit_fraction = 0.03;  // binding limits: the QP then uses the soles' internal force
    cfg.squeeze_weight = weight;
    WholeBodyController wbc(m, cfg);
    WbcOutput out(m);
    EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
    const auto& pose = wbc.data().frame_pose;
    Eigen::Vector3d d = pose[static_cast<std::size_t>(m.frameId(kContactFrames[kLeftSole]))].translation() -
                        pose[static_cast<std::size_t>(m.frameId(kContactFrames[kRightSole]))].translation();
    d.z() = 0.0;
    d.normalize();
    const Eigen::Vector3d df =
        out.contact_wrenches[kRightSole].head<3>() - out.contact_wrenches[kLeftSole].head<3>();
    expectFootConstraints(wbc, out, kRightSole);
    expectFootConstraints(wbc, out, kLeftSole);
    return Result{df.dot(d), out.com_wrench_achieved};
  };
  const Result free = solve(0.0), priced = solve(0.1);
  EXPECT_GT(std::abs(free.squeeze), 1.0);
  EXPECT_LT(std::abs(priced.squeeze), 0.01 * std::abs(free.squeeze));
  // The internal force is in the null space of the CoM wrench: the same wrench is achieved without it.
  EXPECT_LT((priced.achieved - free.achieved).norm(), 1e-3 * free.achieved.norm());
}

// (e) Infeasible QP: the last good solution is kept for max_fallback_ticks, then the step fails.
TEST(WbcFallback, InfeasibleQpFallsBackThenFailsAndLatches) {
  const model::Model& m = toroModel();
  WbcConfig cfg = scenarioConfig("stand");
  // Joint torques of at most 1e-6 of the effort, and soles that must push at least 100 N once active:
  // no wrench satisfies both (the leg Jacobian is invertible), so the QP is infeasible.
  cfg.torque_limit_fraction = 1e-6;
  cfg.feet.min_normal_force = 100.0;
  cfg.max_fallback_ticks = 5;
  WholeBodyController wbc(m, cfg);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  in.active_contacts = {false, false, false, false};  // airborne: w = 0 is the (feasible) solution
  WbcOutput out(m);
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  in.active_contacts[kRightSole] = true;  // the ramp asks for 1 N at once: infeasible
  for (int k = 1; k <= cfg.max_fallback_ticks; ++k) {
    ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kFallback) << k;
    EXPECT_EQ(out.qp_status, qp::QpStatus::kInfeasible);
    EXPECT_EQ(out.fallback_ticks, k);
    EXPECT_EQ(out.contact_wrenches[kRightSole].norm(), 0.0);  // the last good solution (airborne)
  }
  ASSERT_EQ(wbc.step(in, out), WbcStepStatus::kFailed);
  EXPECT_EQ(out.tau.norm(), 0.0);
  // Latched even when the problem becomes feasible again.
  in.active_contacts[kRightSole] = false;
  EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kFailed);
  EXPECT_FALSE(out.qp_run);
  wbc.reset();
  EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kOk);
  EXPECT_EQ(out.fallback_ticks, 0);
}

TEST(WbcFallback, FailureOnTheFirstStepHasNothingToFallBackOn) {
  const model::Model& m = toroModel();
  WbcConfig cfg = scenarioConfig("stand");
  cfg.torque_limit_fraction = 1e-6;
  cfg.feet.min_normal_force = 100.0;
  WholeBodyController wbc(m, cfg);
  WbcOutput out(m);
  EXPECT_EQ(wbc.step(restInput(m, test::standingConfiguration(), false), out), WbcStepStatus::kFailed);
  EXPECT_EQ(out.qp_status, qp::QpStatus::kInfeasible);
}

TEST(WbcInputCheck, NonFiniteOrBadQuaternionInputIsRejected) {
  const model::Model& m = toroModel();
  WholeBodyController wbc(m, scenarioConfig("stand"));
  WbcOutput out(m);
  WbcInput in = restInput(m, test::standingConfiguration(), false);
  in.v[10] = std::nan("");
  EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kInvalidInput);
  EXPECT_EQ(out.tau.norm(), 0.0);
  in = restInput(m, test::standingConfiguration(), false);
  in.q.segment<4>(3) *= 1.5;
  EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kInvalidInput);
  in = restInput(m, test::standingConfiguration(), false);
  in.joint_position_cmd[3] = INFINITY;
  EXPECT_EQ(wbc.step(in, out), WbcStepStatus::kInvalidInput);
  // Not latched: a good input works again.
  EXPECT_EQ(wbc.step(restInput(m, test::standingConfiguration(), false), out), WbcStepStatus::kOk);
}

}  // namespace
}  // namespace toro::wbc

