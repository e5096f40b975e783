// dcm_planner: the stand-up's equations (standup.hpp) against independent computations, and the phase
// machine HOLD -> PUSH -> RISE -> STANDING on synthetic estimates.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "toro/dcm_planner/planner.hpp"
#include "toro/dcm_planner/standup.hpp"
#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"

namespace toro::planning {
namespace {

std::string configPath(const std::string& scenario) {
  return std::string(TORO_PLANNER_CONFIG_DIR) + "/" + scenario + ".yaml";
}

// The DCM dynamics ξ̇ = (ξ − v)/b integrated by RK4 with the VRP moving linearly from v0 to vf in T.
double dcmAtHorizon(double xi0, double v0, double vf, double b, double T) {
  const int n = 20000;
  const double h = T / n;
  double xi = xi0;
  auto f = [&](double t, double x) { return (x - (v0 + (vf - v0) * t / T)) / b; };
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const double k1 = f(t, xi), k2 = f(t + h / 2, xi + h / 2 * k1), k3 = f(t + h / 2, xi + h / 2 * k2),
                 k4 = f(t + h, xi + h * k3);
    xi += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return xi;
}

TEST(StandUpEquations, AlphaMakesTheCutoffDcmReachTheFinalVrpInTheHorizon) {
  for (double b : {0.25, 0.29, 0.31}) {
    for (double T : {0.2, 0.5, 1.0}) {
      const double alpha = switchAlpha(b, T);
      ASSERT_GT(alpha, 0.0);
      ASSERT_LT(alpha, 1.0);
      const Vec3 v{0.6, 0.0, 0.8}, vf{0.0, 0.0, 0.9};
      const Vec3 cut = dcmCutoff(alpha, v, vf);  // eq. (16)
      EXPECT_NEAR(dcmAtHorizon(cut.x, v.x, vf.x, b, T), vf.x, 1e-9) << "b " << b << " T " << T;
      EXPECT_NEAR(dcmAtHorizon(cut.z, v.z, vf.z, b, T), vf.z, 1e-9);
      // A DCM beyond the cutoff (further from v_f) misses v_f: the cutoff is the boundary.
      EXPECT_GT(dcmAtHorizon(cut.x + 0.01, v.x, vf.x, b, T), vf.x + 1e-3);
    }
  }
  EXPECT_TRUE(std::isnan(switchAlpha(0.0, 0.5)));
  EXPECT_TRUE(std::isnan(switchAlpha(0.3, -1.0)));
}

TEST(StandUpEquations, SwitchConditionOnBothSides) {
  // Wall: pushing toward -x, v_f = 0 below the cutoff.
  EXPECT_LT(switchCondition(0.2, 0.25, 0.0), 0.0);  // DCM beyond the cutoff: keep pushing
  EXPECT_GT(switchCondition(0.2, 0.15, 0.0), 0.0);  // DCM between cutoff and v_f: switch eq. (17)
  // Chair: pushing toward +x, v_f = 0 above the cutoff.
  EXPECT_LT(switchCondition(-0.2, -0.25, 0.0), 0.0);
  EXPECT_GT(switchCondition(-0.2, -0.1, 0.0), 0.0);
}

TEST(StandUpEquations, PushAccelerationRampsAsEq25) {
  EXPECT_EQ(pushAcceleration(-1, 5, 0.05, 0.0), 0.0);
  EXPECT_EQ(pushAcceleration(-1, 5, 0.05, -0.1), 0.0);
  EXPECT_NEAR(pushAcceleration(-1, 5, 0.05, 0.05), -2.5, 1e-12);  // half way at t - t0 = K_t
  EXPECT_NEAR(pushAcceleration(1, 5, 0.05, 0.2), 4.0, 1e-12);
  EXPECT_NEAR(pushAcceleration(1, 5, 0.05, 1e3), 5.0, 1e-3);
  double prev = 0;  // monotone, bounded by K
  for (int i = 1; i < 1000; ++i) {
    const double a = pushAcceleration(1, 5, 0.05, i * 1e-3);
    EXPECT_GT(a, prev);
    EXPECT_LT(a, 5.0);
    prev = a;
  }
}

TEST(StandUpEquations, PendulumHeightIsConsistentWithItsDerivatives) {
  // x(t) = 0.25 - 0.3 t - 2 t^2 along 0.2 s: z(x(t)) by eq. (12)-(13) against central differences.
  const double l = 0.83, h = 1e-5;
  auto x = [](double t) { return 0.25 - 0.3 * t - 2.0 * t * t; };
  auto z = [&](double t) { return pendulumHeight(l, x(t), 0, 0).z; };
  for (double t : {0.0, 0.05, 0.1, 0.2}) {
    const PendulumHeight p = pendulumHeight(l, x(t), -0.3 - 4.0 * t, -4.0);
    EXPECT_NEAR(p.z, std::sqrt(l * l - x(t) * x(t)), 1e-12);
    EXPECT_NEAR(p.zd, (z(t + h) - z(t - h)) / (2 * h), 1e-7);
    EXPECT_NEAR(p.zdd, (z(t + h) - 2 * z(t) + z(t - h)) / (h * h), 1e-4);
    EXPECT_NEAR(p.theta, std::asin(x(t) / l), 1e-12);
  }
}

TEST(StandUpEquations, RiseHeightIsTheFinalVrpOfEq15) {
  const double b = 0.3, T = 0.5, alpha = switchAlpha(b, T);
  const double xi0 = 0.93, v0 = 0.85;
  const double zf = riseHeight(xi0, v0, alpha);  // eq. (18)
  // eq. (15): ξ_0 = α v_0 + (1 − α) v_f, and the DCM from ξ_0 with the linear VRP ends on it.
  EXPECT_NEAR(alpha * v0 + (1 - alpha) * zf, xi0, 1e-12);
  EXPECT_NEAR(dcmAtHorizon(xi0, v0, zf, b, T), zf, 1e-9);
}

TEST(StandUpEquations, QuinticBlendStartsFromTheGivenStateAndEndsAtRest) {
  QuinticBlend q;
  q.plan(1.0, 0.8, 0.12, -0.4, -4.5, 0.0);
  double p, v, a;
  q.sample(1.0, p, v, a);
  EXPECT_NEAR(p, 0.12, 1e-12);
  EXPECT_NEAR(v, -0.4, 1e-12);
  EXPECT_NEAR(a, -4.5, 1e-12);
  q.sample(1.8, p, v, a);
  EXPECT_NEAR(p, 0.0, 1e-12);
  EXPECT_NEAR(v, 0.0, 1e-9);
  EXPECT_NEAR(a, 0.0, 1e-9);
  q.sample(5.0, p, v, a);
  EXPECT_NEAR(p, 0.0, 1e-12);
  EXPECT_EQ(v, 0.0);
  // Velocity and acceleration are the derivatives of the position.
  const double h = 1e-6;
  double p1, p2, v1, v2, dummy;
  q.sample(1.3 - h, p1, v1, dummy);
  q.sample(1.3 + h, p2, v2, dummy);
  q.sample(1.3, p, v, a);
  EXPECT_NEAR((p2 - p1) / (2 * h), v, 1e-6);
  EXPECT_NEAR((v2 - v1) / (2 * h), a, 1e-5);
}

TEST(StandUpEquations, CamLawRegionsAndHandOvers) {
  CamLawConfig c;  // x_cor 0.095, x_off 0.02, x_th 0.05
  CamReferenceLaw law(c);
  const double w = 800.0, dt = 1e-3;
  // Region 1 on the +x side: eq. (20) as printed, positive τ (pushes the DCM back toward -x).
  EXPECT_EQ(law.step(0.1, w, dt), 1);
  EXPECT_NEAR(law.torque(), -(0.075 - 0.1) * w, 1e-12);
  EXPECT_NEAR(law.momentum(), dt * law.torque(), 1e-15);
  // ... and mirrored on the -x side.
  CamReferenceLaw mirror(c);
  mirror.step(-0.1, w, dt);
  EXPECT_NEAR(mirror.torque(), -law.torque(), 1e-12);
  // Continuous at the region-1 edge: τ -> 0 as |ξ| -> x_cor - x_off.
  CamReferenceLaw edge(c);
  edge.step(0.075 + 1e-9, w, dt);
  EXPECT_NEAR(edge.torque(), 0.0, 1e-5);
  // Region 2: τ = 0, the momentum held.
  for (int i = 0; i < 50; ++i) law.step(0.1, w, dt);
  const double l1 = law.momentum();
  EXPECT_GT(l1, 0.0);
  EXPECT_EQ(law.step(0.06, w, dt), 2);
  EXPECT_EQ(law.torque(), 0.0);
  EXPECT_EQ(law.momentum(), l1);
  // Region 3: eq. (21) brings τ and l to zero without a jump at the hand-over.
  EXPECT_EQ(law.step(0.01, w, dt), 3);
  EXPECT_NEAR(law.torque(), -dt * c.kp * l1, 1e-12);
  EXPECT_NEAR(law.momentum(), l1 + dt * law.torque(), 1e-12);
  for (int i = 0; i < 3000; ++i) law.step(0.01, w, dt);
  EXPECT_NEAR(law.momentum(), 0.0, 1e-3 * l1);
  EXPECT_NEAR(law.torque(), 0.0, 1e-2 * l1);
}

// Synthetic estimate: CoM at `x` moving with `xd`, the DCM/VRP from b and the achieved acceleration.
PlannerInput estimate(double t, double x, double xd, double xdd, double z = 0.8, double elbow = 1.0) {
  PlannerInput in;
  in.time = t;
  in.estimate_valid = true;
  in.com = {x, 0.0, z};
  in.com_velocity = {xd, 0.0, 0.0};
  in.com_acceleration = {xdd, 0.0, 0.0};
  in.dcm_time_constant = 0.3;
  in.dcm = {x + 0.3 * xd, 0.0, z};
  in.vrp = {x - 0.09 * xdd, 0.0, z};
  in.base_orientation = {0.0, std::sin(0.2), 0.0, std::cos(0.2)};  // leaning 0.4 rad
  in.num_joints = kNumJoints;
  for (std::size_t j = 0; j < kNumJoints; ++j) in.q[j] = 0.3;
  in.q[16] = in.q[22] = elbow;
  return in;
}

// A point-mass CoM that gets what the planner asks for (the achieved acceleration = the reference,
// `gain` of it on x), stepped through a whole stand-up.
struct Sim {
  PhasePlanner planner;
  PlannerOutput out;
  double t = 0, x, xd = 0, xdd = 0, z = 0.79, elbow = 1.0;
  double gain = 1.0;
  Sim(const PlannerConfig& c, double x0) : planner(c), x(x0) {}
  Quat base{0.0, std::sin(0.2), 0.0, std::cos(0.2)};  // leaning 0.4 rad, then the waist reference
  void tick() {
    PlannerInput in = estimate(t, x, xd, xdd, z, elbow);
    in.base_orientation = base;
    planner.step(in, out);
    base = out.waist_orientation_ref;
    xdd = gain * out.com_acceleration_ref.x;
    if (out.com_impedance_mask[0])
      xdd += 100.0 * (out.com_position_ref.x - x) + 20.0 * (out.com_velocity_ref.x - xd);
    xd += 1e-3 * xdd;
    x += 1e-3 * xd;
    z = out.com_position_ref.z > 0 ? out.com_position_ref.z : z;
    t += 1e-3;
  }
};

TEST(StandUpPhases, WallHoldPushSwitchRiseStanding) {
  Sim s(core::loadConfig<PlannerConfig>(configPath("wall")), 0.251);
  while (s.t < 0.0995) s.tick();
  EXPECT_EQ(s.out.phase, Phase::kHold);
  EXPECT_EQ(s.out.com_impedance_mask, (std::array<bool, 3>{true, true, true}));
  // The condition is evaluated and published in HOLD already.
  EXPECT_LT(s.out.condition, 0.0);
  EXPECT_GT(s.out.alpha, 0.0);
  s.tick();
  const double x_now = s.x;
  s.tick();
  ASSERT_EQ(s.out.phase, Phase::kPush);
  EXPECT_NEAR(s.planner.commandTime(), 0.1, 1.5e-3);
  EXPECT_EQ(s.out.com_impedance_mask, (std::array<bool, 3>{false, true, true}));
  EXPECT_LT(s.out.com_acceleration_ref.x, 0.0);  // toward the feet (x_c0 > 0)
  EXPECT_EQ(s.out.com_position_ref.x, x_now);    // x impedance nulled on the estimate
  // A start during the push is refused and counted.
  EXPECT_EQ(s.planner.requestStart(), StartVerdict::kNotHolding);
  EXPECT_EQ(s.planner.refusedStarts(), 1u);
  double switch_at = -1;
  while (s.t < 3.0) {
    s.tick();
    if (switch_at < 0 && s.out.phase == Phase::kRise) {
      switch_at = s.t;
      EXPECT_GT(s.out.condition, 0.0);  // eq. (17) held on the switch tick
      EXPECT_FALSE(s.out.active_contacts[2]);
      EXPECT_FALSE(s.out.active_contacts[3]);
    }
  }
  ASSERT_GT(switch_at, 0.1);
  EXPECT_EQ(s.planner.switchCause(), SwitchCause::kDcmCondition);
  EXPECT_EQ(s.planner.detachCause(), DetachCause::kSwitch);
  EXPECT_EQ(s.planner.detachTime(), s.planner.switchTime());
  EXPECT_EQ(s.out.phase, Phase::kStanding);
  EXPECT_GT(s.planner.standingTime(), s.planner.switchTime());
  EXPECT_NEAR(s.x, 0.0, 0.02);
  EXPECT_GE(s.planner.riseHeightTarget(), 0.85);
  EXPECT_LE(s.planner.riseHeightTarget(), 0.96);
  // The arms went to the configured posture, the waist to upright.
  EXPECT_NEAR(s.out.joint_position_ref[16], 20.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR(s.out.waist_orientation_ref.y, 0.0, 1e-9);
  EXPECT_NEAR(std::abs(s.out.waist_orientation_ref.w), 1.0, 1e-9);
}

TEST(StandUpPhases, NoJumpInTheCoMReferencesAtTheSwitch) {
  Sim s(core::loadConfig<PlannerConfig>(configPath("wall")), 0.251);
  PlannerOutput before;
  double xd_before = 0;
  while (s.out.phase != Phase::kRise && s.t < 2.0) {
    before = s.out;
    xd_before = s.xd;
    s.tick();
  }
  ASSERT_EQ(s.out.phase, Phase::kRise);
  // The rise starts from the estimate (x), the push's acceleration and the pendulum's z reference.
  EXPECT_NEAR(s.out.com_acceleration_ref.x, before.com_acceleration_ref.x, 0.05);
  EXPECT_NEAR(s.out.com_velocity_ref.x, xd_before, 0.01);
  EXPECT_NEAR(s.out.com_position_ref.z, before.com_position_ref.z, 1e-3);
  EXPECT_NEAR(s.out.com_velocity_ref.z, before.com_velocity_ref.z, 0.01);
}

TEST(StandUpPhases, SaturatedPushHoldsTheAccelerationReference) {
  Sim s(core::loadConfig<PlannerConfig>(configPath("wall")), 0.251);
  s.gain = 0.5;  // the contacts give half of what is asked: saturation
  while (s.out.phase != Phase::kPush) s.tick();
  double held = 0;
  for (int i = 0; i < 200 && s.out.phase == Phase::kPush; ++i) {
    s.tick();
    if (s.out.push_saturated && held == 0) held = s.out.com_acceleration_ref.x;
    if (held != 0 && s.out.phase == Phase::kPush) {
      EXPECT_EQ(s.out.com_acceleration_ref.x, held);
    }
  }
  EXPECT_NE(held, 0.0) << "never saturated";
  EXPECT_GT(held, -5.0 * 0.2 / (0.2 + 0.05));  // held early in the ramp, not at its end
}

TEST(StandUpPhases, ElbowSingularityDetachesBeforeTheSwitch) {
  Sim s(core::loadConfig<PlannerConfig>(configPath("wall")), 0.251);
  while (s.t < 0.12) s.tick();
  ASSERT_EQ(s.out.phase, Phase::kPush);
  s.elbow = 0.6;  // below 40 deg
  s.tick();
  s.tick();
  EXPECT_EQ(s.out.phase, Phase::kPush);
  EXPECT_EQ(s.planner.detachCause(), DetachCause::kSingularity);
  EXPECT_FALSE(s.out.active_contacts[2]);
  EXPECT_TRUE(s.out.arm_singularity);
  EXPECT_LT(s.planner.detachTime(), 0.125);
}

TEST(StandUpPhases, FixedTimeBaselineSwitchesAtItsTime) {
  PlannerConfig c = core::loadConfig<PlannerConfig>(configPath("wall"));
  c.standup.switch_mode = SwitchMode::kFixedTime;
  c.standup.fixed_switch_time = 0.4;
  Sim s(c, 0.251);
  while (s.out.phase != Phase::kRise && s.t < 2.0) s.tick();
  EXPECT_EQ(s.planner.switchCause(), SwitchCause::kFixedTime);
  EXPECT_NEAR(s.planner.switchTime() - s.planner.commandTime(), 0.4, 1.5e-3);
}

TEST(StandUpPhases, ChairPushesTowardPlusX) {
  Sim s(core::loadConfig<PlannerConfig>(configPath("chair")), -0.2);
  while (s.t < 0.2) s.tick();
  EXPECT_EQ(s.out.phase, Phase::kPush);
  EXPECT_GT(s.out.com_acceleration_ref.x, 0.0);
}

TEST(StandUpPhases, StartRequestsOnlyInHoldOnAValidEstimate) {
  PlannerConfig c = core::loadConfig<PlannerConfig>(configPath("wall"));
  c.standup.start_time = -1.0;
  PhasePlanner p(c);
  PlannerOutput out;
  EXPECT_EQ(p.requestStart(), StartVerdict::kNotHolding);  // IDLE
  p.step(estimate(0.0, 0.25, 0, 0), out);
  p.step(estimate(0.5, 0.25, 0, 0), out);
  EXPECT_EQ(out.phase, Phase::kHold);  // no start time: held
  EXPECT_EQ(p.requestStart(), StartVerdict::kAccepted);
  EXPECT_EQ(p.requestStart(), StartVerdict::kNotHolding);  // a second start before it acted
  p.step(estimate(0.501, 0.25, 0, 0), out);
  EXPECT_EQ(out.phase, Phase::kPush);
  EXPECT_NEAR(p.commandTime(), 0.501, 1e-12);
  EXPECT_EQ(p.refusedStarts(), 2u);
  // The stand scenario has no stand-up.
  PhasePlanner stand(core::loadConfig<PlannerConfig>(configPath("stand")));
  stand.step(estimate(0.0, 0.0, 0, 0), out);
  EXPECT_EQ(stand.requestStart(), StartVerdict::kNoStandUp);
}

void expectConfigError(const std::string& text, const std::string& key) {
  toro::testing::expectErrorMentioning<ConfigError>([&] { core::parseConfig<PlannerConfig>(text, "w.yaml"); },
                                                    {"w.yaml", key});
}

TEST(StandUpConfigFile, EveryNewKeyIsValidated) {
  const std::string good = toro::testing::readText(configPath("wall"));
  ASSERT_NO_THROW(core::parseConfig<PlannerConfig>(good, "w.yaml"));
  auto replaced = [&](const std::string& from, const std::string& to) {
    return toro::testing::replacedOnce(good, from, to);
  };
  expectConfigError(replaced("acceleration: 5.0", "acceleration: -5.0"), "standup.push.acceleration");
  expectConfigError(replaced("ramp_time: 0.05", "ramp_time: .nan"), "standup.push.ramp_time");
  expectConfigError(replaced("mode: dcm", "mode: energy"), "standup.switch.mode");
  expectConfigError(replaced("horizon: 0.05", "horizon: 0"), "standup.switch.horizon");
  expectConfigError(replaced("elbow_threshold_deg: 40.0", "elbow_threshold_deg: 400"),
                    "standup.detach.elbow_threshold_deg");
  expectConfigError(replaced("[0.0, 10.0, 0.0, 20.0, 0.0, 0.0]", "[0.0, 10.0]"),
                    "standup.detach.arm_posture_deg");
  expectConfigError(replaced("x_th: 0.05", "x_th: 0.09"), "standup.cam.x_th");
  expectConfigError(replaced("max_height: 0.96", "max_height: 0.5"), "standup.rise.max_height");
  expectConfigError(replaced("max_speed: 0.1 ", "max_speed: fast "), "standup.standing.max_speed");
  expectConfigError(replaced("  mass: 79.2", "  mass: 79.2\n  extra: 1"), "standup.extra");
  expectConfigError(replaced("  cam:", "  camera:"), "standup.camera");
}

}  // namespace
}  // namespace toro::planning
