// dcm_planner: the stand behaviour (idle before a valid estimate, quintic CoM transition or hold), the
// shipped scenario configurations and configuration errors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "toro/core/node_options.hpp"
#include "toro/dcm_planner/planner.hpp"
#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"

namespace toro::planning {
namespace {

std::string configPath(const std::string& scenario) {
  return std::string(TORO_PLANNER_CONFIG_DIR) + "/" + scenario + ".yaml";
}

// A valid estimate at time t with the CoM at `com` and a yawed pelvis.
PlannerInput validInput(double t, const Vec3& com, double yaw = 0.0) {
  PlannerInput in;
  in.time = t;
  in.estimate_valid = true;
  in.com = com;
  in.base_orientation = {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
  in.num_joints = kNumJoints;
  for (std::size_t j = 0; j < kNumJoints; ++j) in.q[j] = 0.01 * static_cast<double>(j) - 0.1;
  return in;
}

double comp(const Vec3& v, int i) {
  return i == 0 ? v.x : i == 1 ? v.y : v.z;
}

TEST(DcmPlannerConfig, ShippedScenarioConfigurations) {
  const PlannerConfig stand = core::loadConfig<PlannerConfig>(configPath("stand"));
  EXPECT_EQ(stand.scenario, "stand");
  EXPECT_EQ(stand.contacts, (std::array<bool, 4>{true, true, false, false}));
  EXPECT_EQ(stand.stand_mode, StandMode::kTransition);
  EXPECT_EQ(stand.target_x, 0.0);
  EXPECT_EQ(stand.target_y, 0.0);
  EXPECT_EQ(stand.transition_time, 1.0);
  for (const char* s : {"wall", "chair", "hardware_like"}) {
    const PlannerConfig c = core::loadConfig<PlannerConfig>(configPath(s));
    EXPECT_EQ(c.scenario, s);
    EXPECT_EQ(c.contacts, (std::array<bool, 4>{true, true, true, true})) << s;
    EXPECT_EQ(c.stand_mode, StandMode::kHold) << s;
  }
}

// The planner finds its file by the one scenario-name rule of every process (toro::scenarioName).
TEST(DcmPlannerConfig, ScenarioNameOfAnOption) {
  EXPECT_EQ(toro::scenarioName("wall"), "wall");
  EXPECT_EQ(toro::scenarioName("sim_bridge/config/scenarios/chair.yaml"), "chair");
  EXPECT_EQ(toro::scenarioName("/abs/hardware_like.yaml"), "hardware_like");
}

void expectError(const std::string& text, const std::vector<std::string>& fragments) {
  toro::testing::expectErrorMentioning<ConfigError>([&] { core::parseConfig<PlannerConfig>(text, "p.yaml"); },
                                                    fragments);
}

const char* kGood = R"(version: 1
scenario: stand
contacts: [r_sole, l_sole]
stand:
  mode: transition
  target_xy: [0.0, 0.0]
  target_height: 0.0
  transition_time: 1.0
)";

std::string edited(const std::string& from, const std::string& to) {
  return toro::testing::replacedOnce(kGood, from, to);
}

TEST(DcmPlannerConfig, BadConfigurationNamesFileAndKey) {
  EXPECT_NO_THROW(core::parseConfig<PlannerConfig>(kGood, "p.yaml"));
  expectError(edited("transition_time: 1.0", "transition_time: 0"),
              {"p.yaml", "stand.transition_time", "line"});
  expectError(edited("transition_time: 1.0", "transition_time: .inf"), {"stand.transition_time", "finite"});
  expectError(edited("target_xy: [0.0, 0.0]", "target_xy: [0.0]"), {"stand.target_xy", "2 numbers"});
  expectError(edited("target_height: 0.0", "target_height: -1"), {"stand.target_height"});
  expectError(edited("[r_sole, l_sole]", "[r_sole, l_foot]"), {"contacts[1]", "unknown contact 'l_foot'"});
  expectError(edited("[r_sole, l_sole]", "[r_sole, r_sole, l_sole]"), {"contacts[1]", "twice"});
  expectError(edited("[r_sole, l_sole]", "[r_sole, r_hand]"), {"contacts", "both soles"});
  expectError(edited("mode: transition", "mode: jump"), {"stand.mode", "'jump'"});
  expectError(edited("  transition_time: 1.0\n", "  transition_time: 1.0\n  speed: 3\n"),
              {"stand.speed", "unknown key"});
  expectError(edited("  target_height: 0.0\n", ""), {"stand.target_height", "missing required key"});
  expectError(edited("version: 1", "version: 3"), {"version"});
  expectError("", {"p.yaml", "empty"});
  expectError("version: [1", {"p.yaml", "YAML syntax"});
  expectError(R"(version: 1
scenario: wall
contacts: [r_sole, l_sole]
stand:
  mode: hold
  transition_time: 1.0
)",
              {"stand.transition_time", "unknown key"});
  toro::testing::expectErrorMentioning<ConfigError>(
      [] { core::loadConfig<PlannerConfig>("/nonexistent/stand.yaml"); }, {"/nonexistent/stand.yaml"});
}

TEST(DcmPlanner, IdleWithoutACoMTaskUntilTheEstimateIsValid) {
  PhasePlanner p(core::loadConfig<PlannerConfig>(configPath("wall")));
  PlannerOutput out;
  out.com_impedance_mask = {true, true, true};
  PlannerInput in = validInput(0.0, {0.25, 0.0, 0.79});
  in.estimate_valid = false;
  for (int k = 0; k < 5; ++k) {
    in.time = 0.001 * k;
    p.step(in, out);
    EXPECT_EQ(out.phase, Phase::kIdle);
    EXPECT_EQ(out.com_impedance_mask, (std::array<bool, 3>{false, false, false}));
    EXPECT_EQ(out.active_contacts, (std::array<bool, 4>{true, true, true, true}));
    EXPECT_EQ(out.num_joints, 0u);
    EXPECT_FALSE(p.started());
  }
  in.estimate_valid = true;
  p.step(in, out);
  EXPECT_EQ(out.phase, Phase::kHold);
}

TEST(DcmPlanner, HoldScenariosHoldTheFirstValidState) {
  for (const char* s : {"wall", "chair", "hardware_like"}) {
    PlannerConfig config = core::loadConfig<PlannerConfig>(configPath(s));
    config.standup.start_time = -1.0;  // held until commanded
    PhasePlanner p(config);
    PlannerOutput out;
    const Vec3 com0{0.251, 0.01, 0.79};
    // A leaning pelvis (pitch 0.7 rad, yaw 0.2 rad), not normalised: the reference is the unit
    // quaternion of that orientation, lean included.
    PlannerInput first = validInput(0.5, com0);
    const double pitch = 0.7, yaw0 = 0.2;
    const double cp = std::cos(0.5 * pitch), sp = std::sin(0.5 * pitch), cy = std::cos(0.5 * yaw0),
                 sy = std::sin(0.5 * yaw0);
    const Quat lean{-sy * sp, cy * sp, sy * cp, cy * cp};  // yaw * pitch
    first.base_orientation = {2 * lean.x, 2 * lean.y, 2 * lean.z, 2 * lean.w};
    p.step(first, out);
    for (int k = 1; k < 2000; k += 97) {
      // The estimate moves on; the references do not.
      p.step(validInput(0.5 + 0.001 * k, {0.1, -0.05, 0.85}, -0.3), out);
      EXPECT_EQ(out.phase, Phase::kHold) << s;
      EXPECT_EQ(out.com_position_ref.x, com0.x);
      EXPECT_EQ(out.com_position_ref.y, com0.y);
      EXPECT_EQ(out.com_position_ref.z, com0.z);
      EXPECT_EQ(out.com_velocity_ref.x, 0.0);
      EXPECT_EQ(out.com_acceleration_ref.z, 0.0);
      EXPECT_EQ(out.com_impedance_mask, (std::array<bool, 3>{true, true, true}));
      EXPECT_EQ(out.active_contacts, (std::array<bool, 4>{true, true, true, true}));
      EXPECT_EQ(out.joint_position_ref, first.q);
      EXPECT_NEAR(out.waist_orientation_ref.x, lean.x, 1e-15);
      EXPECT_NEAR(out.waist_orientation_ref.y, lean.y, 1e-15);
      EXPECT_NEAR(out.waist_orientation_ref.z, lean.z, 1e-15);
      EXPECT_NEAR(out.waist_orientation_ref.w, lean.w, 1e-15);
      EXPECT_EQ(out.cam_ref.y, 0.0);
    }
  }
}

TEST(DcmPlanner, StandTransitionReachesTheTargetSmoothly) {
  PhasePlanner p(core::loadConfig<PlannerConfig>(configPath("stand")));
  PlannerOutput out;
  const Vec3 com0{0.03, -0.02, 0.87};
  const double t0 = 2.0, T = 1.0, dt = 0.001;
  // A pitched and yawed pelvis: the waist reference keeps only the yaw.
  PlannerInput first = validInput(t0, com0);
  const double yaw = -0.4, pitch = 0.3;
  const Quat qy{0, 0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)},
      qp{0, std::sin(0.5 * pitch), 0, std::cos(0.5 * pitch)};
  first.base_orientation = {qy.w * qp.x + qy.x * qp.w + qy.y * qp.z - qy.z * qp.y,
                            qy.w * qp.y - qy.x * qp.z + qy.y * qp.w + qy.z * qp.x,
                            qy.w * qp.z + qy.x * qp.y - qy.y * qp.x + qy.z * qp.w,
                            qy.w * qp.w - qy.x * qp.x - qy.y * qp.y - qy.z * qp.z};
  p.step(first, out);
  EXPECT_EQ(out.phase, Phase::kHold);
  EXPECT_NEAR(2.0 * std::atan2(out.waist_orientation_ref.z, out.waist_orientation_ref.w), yaw, 1e-12);
  // Starts at the first valid CoM at rest.
  EXPECT_EQ(out.com_position_ref.x, com0.x);
  EXPECT_EQ(out.com_velocity_ref.x, 0.0);
  EXPECT_EQ(out.com_acceleration_ref.x, 0.0);

  Vec3 prev_p = out.com_position_ref, prev_v = out.com_velocity_ref, prev_a = out.com_acceleration_ref;
  double max_jump_a = 0;
  for (int k = 1; k <= 1500; ++k) {
    const double t = t0 + k * dt;
    p.step(validInput(t, {0.5, 0.5, 0.5}), out);  // the estimate does not steer the reference
    ASSERT_EQ(out.phase, Phase::kHold);
    for (int i = 0; i < 3; ++i) {
      // Consistency: finite differences of the position/velocity match velocity/acceleration (central,
      // O(dt^2)); the acceleration is continuous (no step larger than its bound times dt).
      const double v_fd = (comp(out.com_position_ref, i) - comp(prev_p, i)) / dt;
      const double a_fd = (comp(out.com_velocity_ref, i) - comp(prev_v, i)) / dt;
      EXPECT_NEAR(v_fd, 0.5 * (comp(out.com_velocity_ref, i) + comp(prev_v, i)), 1e-6) << "t " << t;
      EXPECT_NEAR(a_fd, 0.5 * (comp(out.com_acceleration_ref, i) + comp(prev_a, i)), 1e-4) << "t " << t;
      max_jump_a = std::max(max_jump_a, std::abs(comp(out.com_acceleration_ref, i) - comp(prev_a, i)));
    }
    prev_p = out.com_position_ref;
    prev_v = out.com_velocity_ref;
    prev_a = out.com_acceleration_ref;
  }
  // |jerk| of the quintic is at most 60 |d|/T^3 (at τ = 0, 1): the acceleration changes by at most that * dt.
  const double d_max = std::max({std::abs(com0.x), std::abs(com0.y), 0.0});
  EXPECT_LE(max_jump_a, 60.0 * d_max / (T * T * T) * dt * 1.0001);
  // Target: the middle of the feet at the first valid CoM height; at rest after T.
  EXPECT_NEAR(out.com_position_ref.x, 0.0, 1e-15);
  EXPECT_NEAR(out.com_position_ref.y, 0.0, 1e-15);
  EXPECT_NEAR(out.com_position_ref.z, com0.z, 1e-15);
  EXPECT_EQ(out.com_velocity_ref.x, 0.0);
  EXPECT_EQ(out.com_acceleration_ref.y, 0.0);
  // Half way, the quintic is at half the distance with its peak velocity 15/8 |d|/T.
  p.step(validInput(t0 + 0.5 * T, com0), out);
  EXPECT_NEAR(out.com_position_ref.x, 0.5 * com0.x, 1e-12);
  EXPECT_NEAR(out.com_velocity_ref.x, -15.0 / 8.0 * com0.x / T, 1e-12);
  EXPECT_NEAR(out.com_acceleration_ref.x, 0.0, 1e-12);
  EXPECT_EQ(out.com_impedance_mask, (std::array<bool, 3>{true, true, true}));
  EXPECT_EQ(out.active_contacts, (std::array<bool, 4>{true, true, false, false}));
  EXPECT_EQ(out.joint_position_ref, first.q);
  EXPECT_EQ(out.num_joints, kNumJoints);
}

TEST(DcmPlanner, ConfiguredTargetHeight) {
  PlannerConfig c = core::loadConfig<PlannerConfig>(configPath("stand"));
  c.target_height = 0.95;
  c.target_x = 0.01;
  c.transition_time = 0.5;
  PhasePlanner p(c);
  PlannerOutput out;
  p.step(validInput(0.0, {0.0, 0.0, 0.85}), out);
  p.step(validInput(0.6, {0.0, 0.0, 0.85}), out);
  EXPECT_DOUBLE_EQ(out.com_position_ref.z, 0.95);
  EXPECT_DOUBLE_EQ(out.com_position_ref.x, 0.01);
  EXPECT_THROW(PhasePlanner([] {
                 PlannerConfig bad;
                 bad.transition_time = -1;
                 return bad;
               }()),
               std::invalid_argument);
}

TEST(DcmPlanner, EstimateLostAfterStartAborts) {
  PhasePlanner p(core::loadConfig<PlannerConfig>(configPath("stand")));
  PlannerOutput out;
  p.step(validInput(0.0, {0.05, 0.0, 0.85}), out);
  p.step(validInput(0.3, {0.05, 0.0, 0.85}), out);
  const Vec3 frozen = out.com_position_ref;
  PlannerInput lost = validInput(0.301, {0.05, 0.0, 0.85});
  lost.estimate_valid = false;
  p.step(lost, out);
  EXPECT_EQ(out.phase, Phase::kAbort);
  EXPECT_EQ(out.com_position_ref.x, frozen.x);
  p.step(validInput(0.302, {0.05, 0.0, 0.85}), out);  // sticky
  EXPECT_EQ(out.phase, Phase::kAbort);
}

TEST(DcmPlanner, UnusableFirstEstimateIsNotLatched) {
  PhasePlanner p(core::loadConfig<PlannerConfig>(configPath("stand")));
  PlannerOutput out;
  PlannerInput bad = validInput(0.0, {std::nan(""), 0.0, 0.85});
  p.step(bad, out);
  EXPECT_EQ(out.phase, Phase::kIdle);
  bad = validInput(0.0, {0.0, 0.0, 0.85});
  bad.num_joints = 12;
  p.step(bad, out);
  EXPECT_EQ(out.phase, Phase::kIdle);
  EXPECT_EQ(p.rejectedInputs(), 2u);
  p.step(validInput(0.001, {0.02, 0.0, 0.85}), out);
  EXPECT_EQ(out.phase, Phase::kHold);
  EXPECT_EQ(out.com_position_ref.x, 0.02);
}

}  // namespace
}  // namespace toro::planning
