// Balance through the real processes (issue 5): sim_bridge (Bullet) -> state_estimator -> dcm_planner ->
// cam_optimizer -> wbc -> sim_bridge over Fast DDS, started by the deploy launcher in lockstep (and once
// in realtime). The figures are computed here from the recordings (bridge.csv: ground truth and the
// measured contact wrenches; wbc.csv: the commanded CoM and the QP's contact wrenches; estimator.csv:
// the estimate, joined by tick with the ground truth), independently of toro_report, whose summary.json is
// checked to carry the same verdicts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "harness.hpp"
#include "toro/core/robot_layout.hpp"

using namespace std::chrono_literals;
using namespace toro::test;

namespace {

constexpr double kPushStart = 1.0;     // [s] simulation time of a push
constexpr double kPushDuration = 0.1;  // [s]

// |ground-truth CoM - commanded CoM| per bridge tick where the wbc computed torques (tick -> error).
std::map<long long, double> comErrorByTick(const ChainRun& r) {
  const std::map<long long, std::size_t> bridge_row = rowOfTick(r.bridge);
  std::map<long long, double> e;
  for (std::size_t i = 0; i < r.wbc.rows.size(); ++i) {
    const double st = r.wbc.at(i, "step_status");
    if (st != 0.0 && st != 1.0) continue;
    const auto b = bridge_row.find(std::llround(r.wbc.at(i, "tick")));
    if (b == bridge_row.end()) continue;
    const std::size_t k = b->second;
    e[b->first] = std::hypot(r.bridge.at(k, "gt_com_x") - r.wbc.at(i, "com_cmd_x"),
                             r.bridge.at(k, "gt_com_y") - r.wbc.at(i, "com_cmd_y"),
                             r.bridge.at(k, "gt_com_z") - r.wbc.at(i, "com_cmd_z"));
  }
  return e;
}

// Largest CoM error over the ticks with time >= t0 [s] (1 kHz ticks: tick = time / 1 ms).
double maxComErrorFrom(const std::map<long long, double>& e, double t0) {
  double m = 0;
  for (auto it = e.lower_bound(std::llround(t0 * 1000.0)); it != e.end(); ++it) m = std::max(m, it->second);
  return m;
}

int countQpProblems(const ChainRun& r) {
  int n = 0;
  for (std::size_t i = 0; i < r.wbc.rows.size(); ++i) {
    const double st = r.wbc.at(i, "step_status");
    n += st == 1.0 || st == 2.0 || st == 3.0;
  }
  return n;
}

// Largest estimator errors against the ground truth of their tick over the valid ticks, optionally excluding
// a time window [skip_from, skip_to) for the observer's velocity (see the push test).
struct EstimatorError {
  double position = 0;            // observer eq. (23)-(24) CoM, the published estimate [m]
  double velocity = 0;            // observer CoM velocity [m/s]
  double velocity_in_window = 0;  // observer CoM velocity inside the skipped window [m/s]
  double position_in_window = 0;  // observer CoM inside the skipped window [m]
  double kinematic_position = 0, kinematic_velocity = 0;  // the observer's input (kinematics + IMU)
  std::size_t valid_ticks = 0;
};
EstimatorError estimatorError(const ChainRun& r, double skip_from = 1e9, double skip_to = 1e9) {
  // The truth of each tick: bridge.csv's gt_ columns (on CAN, runChain joined the emulator's in).
  const Recording& truth = r.bridge;
  const std::map<long long, std::size_t> truth_row = rowOfTick(truth);
  EstimatorError out;
  for (std::size_t i = 0; i < r.estimator.rows.size(); ++i) {
    const auto g = truth_row.find(std::llround(r.estimator.at(i, "tick")));
    if (r.estimator.at(i, "valid") == 0.0 || g == truth_row.end()) continue;
    const std::size_t k = g->second;
    auto d = [&](const char* a, const char* b) { return r.estimator.at(i, a) - truth.at(k, b); };
    const double t = r.estimator.at(i, "time");
    const double ep = std::hypot(d("com_x", "gt_com_x"), d("com_y", "gt_com_y"), d("com_z", "gt_com_z"));
    const double ev =
        std::hypot(d("com_vx", "gt_com_vx"), d("com_vy", "gt_com_vy"), d("com_vz", "gt_com_vz"));
    if (!std::isfinite(ep) || !std::isfinite(ev)) continue;  // as toro_report: a tick without its truth
    if (t >= skip_from && t < skip_to) {
      out.velocity_in_window = std::max(out.velocity_in_window, ev);
      out.position_in_window = std::max(out.position_in_window, ep);
    } else {
      out.velocity = std::max(out.velocity, ev);
      out.position = std::max(out.position, ep);
    }
    out.kinematic_position = std::max(
        out.kinematic_position,
        std::hypot(d("com_meas_x", "gt_com_x"), d("com_meas_y", "gt_com_y"), d("com_meas_z", "gt_com_z")));
    out.kinematic_velocity = std::max(out.kinematic_velocity,
                                      std::hypot(d("com_meas_vx", "gt_com_vx"), d("com_meas_vy", "gt_com_vy"),
                                                 d("com_meas_vz", "gt_com_vz")));
    ++out.valid_ticks;
  }
  return out;
}

// toro_report's "estimator" block carries the same figures (its own join of the same recordings).
void expectReportedEstimatorError(const ChainRun& r, const EstimatorError& est) {
  EXPECT_EQ(jsonNumber(r.summary, "ticks_valid").value_or(-1), static_cast<double>(est.valid_ticks))
      << r.summary;
  EXPECT_NEAR(jsonNumber(r.summary, "com_velocity_error_max_mps").value_or(-1),
              std::max(est.velocity, est.velocity_in_window), 1e-9)
      << r.summary;
}

// The robot stayed up: the pelvis never dropped by more than 15 cm and the feet never left the ground.
void expectUpright(const ChainRun& r, bool hands_may_touch) {
  ASSERT_FALSE(r.bridge.rows.empty());
  const double z0 = r.bridge.at(0, "gt_base_z");
  double zmin = z0;
  std::size_t sole_lost = 0, hand_touch = 0;
  bool landed = false;  // the robot spawns 0.2 mm above the ground: soles count once both touched
  for (std::size_t i = 0; i < r.bridge.rows.size(); ++i) {
    zmin = std::min(zmin, r.bridge.at(i, "gt_base_z"));
    const bool both = r.bridge.at(i, "r_sole_contact") != 0.0 && r.bridge.at(i, "l_sole_contact") != 0.0;
    landed |= both;
    sole_lost += landed && !both;
    hand_touch += r.bridge.at(i, "r_hand_contact") != 0.0 || r.bridge.at(i, "l_hand_contact") != 0.0;
  }
  EXPECT_GT(zmin, z0 - 0.15) << "the pelvis dropped: the robot fell (" << r.dir << ")";
  EXPECT_EQ(sole_lost, 0u) << "a sole left the ground (" << r.dir << ")";
  if (!hands_may_touch) {
    EXPECT_EQ(hand_touch, 0u) << "a hand touched something (" << r.dir << ")";
  }
  EXPECT_EQ(jsonNumber(r.summary, "safe_mode_ticks").value_or(-1), 0.0) << r.summary;
  EXPECT_NE(r.summary.find("\"fell\": false"), std::string::npos) << r.summary;
}

// On the wall clock the controller sees stale and irregular states: the CoM stays within 1 cm of its
// target after 1 s (lockstep: 5 mm), the QP may fall back on its last good solution for a few ticks
// (the designed, bounded response) but the controller never fails. Returns the settled CoM error [m].
double expectWallClockControl(const ChainRun& r) {
  const double settled = maxComErrorFrom(comErrorByTick(r), 1.0);
  EXPECT_LT(settled, 0.01) << r.dir;
  int failed = 0;
  for (std::size_t i = 0; i < r.wbc.rows.size(); ++i) {
    const double st = r.wbc.at(i, "step_status");
    failed += st == 2.0 || st == 3.0;
  }
  EXPECT_EQ(failed, 0) << "the wbc failed (beyond its fallback ticks) (" << r.dir << ")";
  EXPECT_LT(countQpProblems(r), 50) << "QP fallback ticks (" << r.dir << ")";
  return settled;
}

// Standing: 10 s in double support; CoM within 5 mm of its target after settling; no QP failure; the
// estimator within 5 mm / 2 cm/s of ground truth.
TEST(BalanceChain, StandsTenSecondsWithTheCoMOnTarget) {
  const ChainRun r = runChain("balance_stand", 31, "stand", 10000);
  ASSERT_EQ(r.bridge.rows.size(), 10000u) << r.dir;
  ASSERT_GT(r.wbc.rows.size(), 9000u) << "the wbc computed too few ticks: " << r.dir;
  expectUpright(r, false);
  const auto e = comErrorByTick(r);
  ASSERT_GT(e.size(), 9000u);
  const double settled = maxComErrorFrom(e, 1.0);
  EXPECT_LT(settled, 0.005) << "CoM error after settling";
  EXPECT_EQ(countQpProblems(r), 0);
  const auto est = estimatorError(r);
  EXPECT_GT(est.valid_ticks, 9000u);
  EXPECT_LT(est.position, 0.005);
  EXPECT_LT(est.velocity, 0.02);
  EXPECT_LT(est.kinematic_position, 0.005);
  EXPECT_LT(est.kinematic_velocity, 0.02);
  expectReportedEstimatorError(r, est);
  // Nothing reads the truth outside truth mode: the bridge does not even write it.
  const HealthReport bridge_health = readHealthReport(r.dir, "sim_bridge");
  ASSERT_EQ(bridge_health.writers.count("toro/ground_truth"), 1u) << r.dir;
  EXPECT_EQ(bridge_health.writers.at("toro/ground_truth").samples, 0u) << r.dir;
  EXPECT_EQ(readHealthReport(r.dir, "state_estimator").readers.count("toro/ground_truth"), 0u) << r.dir;
  EXPECT_EQ(jsonNumber(r.summary, "qp_failures").value_or(-1), 0.0) << r.summary;
  EXPECT_NEAR(jsonNumber(r.summary, "com_error_max_settled_m").value_or(1.0), settled, 1e-3) << r.summary;
  EXPECT_EQ(jsonNumber(r.summary, "deadline_misses").value_or(-1), 0.0) << r.summary;
  RecordProperty("com_error_settled_max_mm", std::to_string(settled * 1e3));
  RecordProperty("estimator_com_error_max_mm", std::to_string(est.position * 1e3));
  RecordProperty("estimator_com_velocity_error_max_mm_s", std::to_string(est.velocity * 1e3));
  std::cout << "stand: CoM error settled max " << settled * 1e3 << " mm; estimator CoM error max "
            << est.position * 1e3 << " mm, velocity " << est.velocity * 1e3 << " mm/s\n";
}

// Truth mode (diagnosis only, the one mode in which the estimator takes toro/ground_truth): every estimate
// is the simulator's truth of its own tick (lockstep waits for it), and the chain balances on it.
TEST(BalanceChain, TruthModeEstimatesAreTheTruthOfTheirTick) {
  constexpr int kTicks = 2000;
  const ChainRun r = runChain("balance_truth_mode", 33, "stand", kTicks, {"--set", "estimator_source=truth"});
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(kTicks)) << r.dir;
  expectUpright(r, false);
  const std::map<long long, std::size_t> bridge_row = rowOfTick(r.bridge);
  std::size_t valid = 0;
  for (std::size_t i = 0; i < r.estimator.rows.size(); ++i) {
    const auto b = bridge_row.find(std::llround(r.estimator.at(i, "tick")));
    if (r.estimator.at(i, "valid") == 0.0 || b == bridge_row.end()) continue;
    ++valid;
    for (const char* a : {"x", "y", "z"}) {
      ASSERT_EQ(r.estimator.at(i, std::string("com_") + a),
                r.bridge.at(b->second, std::string("gt_com_") + a))
          << "tick " << b->first << " (" << r.dir << ")";
      ASSERT_EQ(r.estimator.at(i, std::string("base_") + a),
                r.bridge.at(b->second, std::string("gt_base_") + a))
          << "tick " << b->first << " (" << r.dir << ")";
    }
  }
  EXPECT_GT(valid, static_cast<std::size_t>(kTicks - 10)) << "truth mode without the truth of its ticks";
  const HealthReport bridge_health = readHealthReport(r.dir, "sim_bridge");
  ASSERT_EQ(bridge_health.writers.count("toro/ground_truth"), 1u) << r.dir;
  EXPECT_GE(bridge_health.writers.at("toro/ground_truth").samples, static_cast<std::uint64_t>(kTicks))
      << r.dir;
  EXPECT_EQ(jsonNumber(r.summary, "ticks_valid").value_or(-1), static_cast<double>(valid)) << r.summary;
  EXPECT_EQ(jsonNumber(r.summary, "com_velocity_error_max_mps").value_or(-1), 0.0) << r.summary;
}

// Pushes on the pelvis, 0.1 s each: the robot stays up on its soles and the CoM returns within 1 cm of
// its target within 3 s of the end of the push; the estimator stays within 5 mm / 2 cm/s throughout.
struct Push {
  const char* name;
  double fx, fy;
};
void PrintTo(const Push& p, std::ostream* os) {
  *os << p.name << " (" << p.fx << ", " << p.fy << ") N";
}
class BalancePush : public ::testing::TestWithParam<Push> {};

TEST_P(BalancePush, SurvivesAndReturnsWithinOneCentimetre) {
  const Push p = GetParam();
  std::ostringstream push;
  push << "push=" << kPushStart << ":" << p.fx << "," << p.fy << ",0:" << kPushDuration;
  const double settle_by = kPushStart + kPushDuration + 3.0;
  const int ticks = static_cast<int>(std::lround((settle_by + 0.5) * 1000));
  const ChainRun r =
      runChain(std::string("balance_push_") + p.name, 40 + static_cast<int>(p.fx + 3 * p.fy) % 50, "stand",
               ticks, {"--set", push.str()});
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(ticks)) << r.dir;
  // The push was applied: the ground-truth external force shows it for 0.1 s.
  double fmax = 0;
  std::size_t pushed_ticks = 0;
  for (std::size_t i = 0; i < r.bridge.rows.size(); ++i) {
    const double f = std::hypot(r.bridge.at(i, "gt_ext_fx"), r.bridge.at(i, "gt_ext_fy"));
    fmax = std::max(fmax, f);
    pushed_ticks += f > 1.0;
  }
  EXPECT_NEAR(fmax, std::hypot(p.fx, p.fy), 1e-6) << "the push was not applied: " << r.dir;
  EXPECT_NEAR(static_cast<double>(pushed_ticks), kPushDuration * 1000, 1.0);
  expectUpright(r, false);
  const auto e = comErrorByTick(r);
  const double before = maxComErrorFrom(e, 0.5) - 0;  // includes the push
  const double after = maxComErrorFrom(e, settle_by);
  EXPECT_LT(after, 0.01) << "CoM not back within 1 cm 3 s after the push";
  EXPECT_EQ(countQpProblems(r), 0);
  // The observer eq. (23)-(24) integrates the CoM acceleration of the QP's wrench, which cannot contain the
  // unmeasured push: while the push lasts its velocity lags by a/K_d = F/(m K_d) (46 mm/s for 100 N with
  // the paper's K_d = 25 1/s) and recovers with the time constant 1/K_d = 40 ms after it. So: < 2 cm/s
  // outside [push start, push end + 0.3 s], within 1.5 F/(m K_d) + 2 cm/s inside it, and its position
  // (integrating that lag, K_p = 10 1/s) < 5 mm outside, < 5 mm + the lag times the push duration inside;
  // its input, the kinematic CoM (what the wbc's model uses), < 5 mm and < 2 cm/s throughout.
  const auto est = estimatorError(r, kPushStart, kPushStart + kPushDuration + 0.3);
  const double lag = std::hypot(p.fx, p.fy) / (79.2 * 25.0);
  const double lag_bound = 1.5 * lag + 0.02;
  EXPECT_LT(est.position, 0.005) << "estimator (observer) CoM error outside the push";
  EXPECT_LT(est.position_in_window, 0.005 + lag * kPushDuration)
      << "estimator (observer) CoM error while pushed";
  EXPECT_LT(est.kinematic_position, 0.005) << "kinematic CoM error during the push";
  EXPECT_LT(est.velocity, 0.02) << "observer CoM velocity error outside the push";
  EXPECT_LT(est.velocity_in_window, lag_bound) << "observer CoM velocity error while pushed";
  EXPECT_LT(est.kinematic_velocity, 0.02) << "kinematic CoM velocity error during the push";
  RecordProperty("com_error_peak_mm", std::to_string(before * 1e3));
  std::cout << "push " << p.name << ": CoM error peak " << before * 1e3 << " mm, after 3 s " << after * 1e3
            << " mm; estimator max " << est.position * 1e3 << " mm, velocity " << est.velocity * 1e3
            << " mm/s (while pushed " << est.position_in_window * 1e3 << " mm, "
            << est.velocity_in_window * 1e3 << " mm/s); kinematic " << est.kinematic_position * 1e3 << " mm, "
            << est.kinematic_velocity * 1e3 << " mm/s\n";
}

std::string pushName(const ::testing::TestParamInfo<Push>& info) {
  return info.param.name;
}

INSTANTIATE_TEST_SUITE_P(Pelvis, BalancePush,
                         ::testing::Values(Push{"x100", 100, 0}, Push{"minus_x100", -100, 0},
                                           Push{"y100", 0, 100}, Push{"minus_y100", 0, -100},
                                           Push{"x200", 200, 0}, Push{"minus_x200", -200, 0}),
                         pushName);

// Multi-contact hold: a scenario's IK posture held still for 5 s on all four contacts; the hand forces
// the simulator measures (world axes) agree with the ones the QP commanded within 10 % (averaged over
// 100 ms windows, the command of tick k against the force measured after the step that applies it, the
// step of tick k + kLockstepCommandDelay), the CoM stays within
// 1.5 cm of its target and still (< 5 mm of drift and < 2 cm/s after 1 s), no QP failure.
void expectMultiContactHold(const std::string& scenario, int salt) {
  constexpr int kTicks = 5000;
  // The scenario's stand-up is not started: the start posture is held.
  const ChainRun r =
      runChain("balance_hold_" + scenario, salt, scenario, kTicks, {"--set", "standup_start=-1"});
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(kTicks)) << r.dir;
  expectUpright(r, true);
  EXPECT_EQ(countQpProblems(r), 0);
  const auto e = comErrorByTick(r);
  const double com_error = maxComErrorFrom(e, 0.5);
  EXPECT_LT(com_error, 0.015) << "CoM moved off its target";
  // Still: after 1 s the CoM moves less than 5 mm in all and never faster than 2 cm/s.
  double max_speed = 0, drift = 0;
  for (std::size_t i = 1000; i < r.bridge.rows.size(); ++i) {
    max_speed = std::max(max_speed, std::hypot(r.bridge.at(i, "gt_com_vx"), r.bridge.at(i, "gt_com_vy"),
                                               r.bridge.at(i, "gt_com_vz")));
    drift = std::max(drift, std::hypot(r.bridge.at(i, "gt_com_x") - r.bridge.at(1000, "gt_com_x"),
                                       r.bridge.at(i, "gt_com_y") - r.bridge.at(1000, "gt_com_y"),
                                       r.bridge.at(i, "gt_com_z") - r.bridge.at(1000, "gt_com_z")));
  }
  EXPECT_LT(max_speed, 0.02) << "the CoM is not still";
  EXPECT_LT(drift, 0.005) << "the CoM drifts";
  const std::map<long long, std::size_t> wbc_row = rowOfTick(r.wbc);
  double worst = 0, mean_norm = 0;
  int windows = 0;
  for (const char* hand : {"r_hand", "l_hand"}) {
    const std::string h(hand);
    for (std::size_t w0 = 500; w0 + 101 + kLockstepCommandDelay < r.bridge.rows.size(); w0 += 100) {
      double cmd[3] = {0, 0, 0}, meas[3] = {0, 0, 0};
      int n = 0;
      for (std::size_t i = w0; i < w0 + 100; ++i) {
        const auto it = wbc_row.find(std::llround(r.bridge.at(i, "tick")));
        if (it == wbc_row.end()) continue;
        const char* axes[3] = {"fx", "fy", "fz"};
        for (int a = 0; a < 3; ++a) {
          cmd[a] += r.wbc.at(it->second, "cmd_" + h + "_" + axes[a]);
          meas[a] += r.bridge.at(i + 1 + kLockstepCommandDelay, "gt_" + h + "_" + axes[a]);
        }
        ++n;
      }
      ASSERT_GT(n, 90) << "the wbc did not compute this window";
      const double dn = std::hypot(cmd[0] - meas[0], cmd[1] - meas[1], cmd[2] - meas[2]) / n;
      const double cn = std::hypot(cmd[0], cmd[1], cmd[2]) / n;
      ASSERT_GT(cn, 5.0) << h << ": the QP commands no hand force at tick " << w0;
      worst = std::max(worst, dn / cn);
      mean_norm += cn;
      ++windows;
    }
  }
  EXPECT_LT(worst, 0.10) << "measured hand forces differ from the commanded ones by more than 10 %";
  ::testing::Test::RecordProperty("hand_force_relative_error_max", std::to_string(worst));
  std::cout << scenario << " hold: CoM error max " << com_error * 1e3 << " mm, drift after 1 s "
            << drift * 1e3 << " mm, CoM speed max " << max_speed * 1e3
            << " mm/s, hand force |measured - commanded| / |commanded| max " << worst * 100 << " % (mean |f| "
            << mean_norm / windows << " N)\n";
}

// Realtime: the standing test on the wall clock for 30 s. Timing figures (missed ticks, deadline misses,
// state -> torque latency, command age) are reported, not asserted (they measure the machine); the
// behaviour is: the robot stays up on its soles, the bridge never needs its safe mode, the CoM stays
// within 1 cm of its target, the controller never fails. Supervision is relaxed for this run: five
// processes without real-time scheduling on the shared 2-core CI machine see stalls of 10-20 ms
// (command ages of 11 and 19 ticks in two CI runs), so the bridge watchdog allows 100 ticks instead of
// 3 and the realtime DDS deadline is 100 ms instead of 10 (a copy of the QoS file); the summary's
// ticks_command_lag_over_3 and the deadline counts say how often the production limits would have
// tripped.
TEST(BalanceRealtime, StandsThirtySecondsOnTheWallClock) {
  constexpr int kTicks = 30000;
  const std::string qos = freshDir("balance_realtime_qos") + "/qos.xml";
  ASSERT_GT(writeQosWithRealtimeDeadline(qos, 100'000'000), 0)
      << "the QoS file has no 10 ms realtime deadline";
  const ChainRun r =
      runChain("balance_realtime", 71, "stand", kTicks,
               {"--set", "realtime_max_lag=100", "--set", "qos_file=" + qos}, "realtime", 180s);
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(kTicks)) << r.dir;
  expectUpright(r, false);
  // On the wall clock the controller sees stale and irregular states (command ages up to 10-20 ticks on
  // the CI machine): the CoM stays within 1 cm (lockstep: 5 mm), the QP may fall back on its last good
  // solution for a few ticks (the designed, bounded response; one tick in one of four CI runs) but the
  // controller never fails.
  const double settled = expectWallClockControl(r);
  std::cout << "realtime com_error_settled_max_mm = " << settled * 1e3
            << ", qp_fallback_ticks = " << countQpProblems(r) << "\n";
  for (const char* k :
       {"missed_ticks", "deadline_misses", "latency_us_p50", "latency_us_p99", "latency_us_max",
        "ticks_per_s", "command_lag_max_ticks", "ticks_command_lag_over_3"}) {
    const auto v = jsonNumber(r.summary, k);
    ASSERT_TRUE(v.has_value()) << k << " missing from summary.json";
    RecordProperty(k, std::to_string(*v));
    std::cout << "realtime " << k << " = " << *v << "\n";
  }
}

// Standing 10 s through the CAN path (issue 6): hw_bridge on the five user-space CAN FD buses of the
// robot's plan, the drive emulator playing the 27 CiA 402 drives, the IMU and the F/T sensors on the
// same Bullet world, the same four services. Realtime (hardware cannot be stepped), with the
// supervision relaxed for a shared 2-core machine (toro_buses_emulated.yaml: PDO/heartbeat timeouts;
// 200 ms DDS deadline; 100-tick command watchdog); the buses, frames and loads are the robot's.
TEST(BalanceCan, StandsTenSecondsThroughTheCanBusesAndTheDriveEmulator) {
  constexpr int kTicks = 10000;
  const std::string qos = freshDir("balance_can_qos") + "/qos.xml";
  ASSERT_GT(writeQosWithRealtimeDeadline(qos, 200'000'000), 0)
      << "the QoS file has no 10 ms realtime deadline";
  const ChainRun r = runChain("balance_can", 73, "stand", kTicks,
                              {"--set", "bridge=can", "--set",
                               "bus_file=" + repoDir() + "/hw_bridge/canopen/config/toro_buses_emulated.yaml",
                               "--set", "realtime_max_lag=100", "--set", "qos_file=" + qos},
                              "realtime", 180s);
  // A state is published from the first complete feedback on (a few ticks after the start).
  ASSERT_GT(r.bridge.rows.size(), static_cast<std::size_t>(kTicks - 100)) << r.dir;
  expectUpright(r, false);
  ASSERT_GT(comErrorByTick(r).size(), 5000u) << "the wbc computed torques on too few ticks (" << r.dir << ")";
  const double settled = expectWallClockControl(r);

  // The controller's torques reached the drives: every tick after the first command sent the torques
  // (command status Ok) and the encoded target is the requested torque within half a per mille of the
  // largest rated torque (88 N·m: 0.044 N·m); what the emulated drives applied during the step of tick k is
  // exactly what was encoded at the tick of the last SYNC their bus delivered (tau_tick_<joint>, recorded by
  // the emulator): tick k, or an earlier one when that bus's SYNC came after the emulator's gather timeout
  // and the drives held their committed torque (rare: a few steps per run, the master late on a loaded
  // machine; one bus was once seen 5 ticks behind during a 29 ms stall of hw_bridge).
  ASSERT_FALSE(r.hw.rows.empty());
  std::map<long long, std::size_t> hw_row;
  std::size_t commanded = 0;
  long long first = -1;
  for (std::size_t i = 0; i < r.hw.rows.size(); ++i) {
    const long long tick = std::llround(r.hw.at(i, "tick"));
    hw_row[tick] = i;
    if (tick >= kTicks) continue;  // stopping: safe-state output
    if (r.hw.at(i, "command_status") != 0.0) {
      EXPECT_LT(first, 0) << "tick " << tick << ": command status " << r.hw.at(i, "command_status")
                          << " after the first command (tick " << first << ")";
      continue;
    }
    if (first < 0) first = tick;
    ++commanded;
    for (auto j : toro::kJointNames) {
      const std::string n(j);
      ASSERT_LE(std::abs(r.hw.at(i, "tau_sent_" + n) - r.hw.at(i, "tau_requested_" + n)), 0.045)
          << "tick " << tick << " " << n;
    }
  }
  EXPECT_GT(commanded, static_cast<std::size_t>(kTicks - 1000)) << "commanded from tick " << first;
  std::size_t applied_checked = 0, applied_lagging = 0;
  long long max_lag = 0;
  for (std::size_t i = 0; i < r.truth.rows.size(); ++i) {
    const long long tick = std::llround(r.truth.at(i, "tick"));
    if (tick < first + 1 || tick >= kTicks) continue;
    bool lagging = false;
    for (auto j : toro::kJointNames) {
      const std::string n(j);
      const double applied = r.truth.at(i, "tau_applied_" + n);
      const long long from = std::llround(r.truth.at(i, "tau_tick_" + n));
      ASSERT_LE(from, tick) << "step of tick " << tick << ": " << n << " applies the torque of a later tick";
      const auto sent = hw_row.find(from);
      ASSERT_TRUE(sent != hw_row.end())
          << "step of tick " << tick << ": " << n << " applies the torque of tick " << from
          << ", which has no bridge row";
      ASSERT_EQ(applied, r.hw.at(sent->second, "tau_sent_" + n))
          << "step of tick " << tick << ": " << n << " applied " << applied << " N·m, the bridge sent "
          << r.hw.at(sent->second, "tau_sent_" + n) << " at tick " << from << " (its bus's last SYNC)";
      lagging |= from < tick;
      max_lag = std::max(max_lag, tick - from);
    }
    ++applied_checked;
    applied_lagging += lagging;
  }
  EXPECT_GT(applied_checked, commanded - 100);
  EXPECT_LT(applied_lagging, applied_checked / 100)
      << "steps that applied an earlier tick's torque (a bus's SYNC late; at most " << max_lag << " ticks)";

  // The estimator on the CAN sensor frames (IMU and F/T PDOs, encoder counts) against the emulator's
  // ground truth (ground_truth.csv): as on sim_bridge, within 5 mm and 2 cm/s.
  const auto est = estimatorError(r);
  EXPECT_GT(est.valid_ticks, static_cast<std::size_t>(kTicks - 1000))
      << "estimates without the emulator's truth of their tick?";
  EXPECT_LT(est.position, 0.005);
  EXPECT_LT(est.velocity, 0.02);
  EXPECT_LT(est.kinematic_position, 0.005);
  expectReportedEstimatorError(r, est);

  std::vector<double> feedback;
  std::size_t complete = 0;
  for (std::size_t i = 0; i < r.timing.rows.size(); ++i) {
    feedback.push_back(r.timing.at(i, "feedback_us"));
    complete += r.timing.at(i, "feedback_complete") != 0.0;
  }
  ASSERT_FALSE(feedback.empty()) << "bridge_timing.csv has no rows (" << r.dir << ")";
  std::sort(feedback.begin(), feedback.end());
  std::cout << "can estimator com_error_max_mm = " << est.position * 1e3
            << ", com_velocity_error_max_mm_s = " << est.velocity * 1e3
            << ", kinematic com_error_max_mm = " << est.kinematic_position * 1e3 << "\n";
  std::cout << "can com_error_settled_max_mm = " << settled * 1e3
            << ", qp_fallback_ticks = " << countQpProblems(r)
            << ", sync_to_feedback_us p50 = " << feedback[feedback.size() / 2]
            << " p99 = " << feedback[feedback.size() * 99 / 100] << ", feedback complete in time " << complete
            << " of " << r.timing.rows.size() << "\n";
  for (const char* k : {"ticks_per_s", "missed_ticks", "latency_us_p50", "latency_us_p99", "latency_us_max",
                        "command_lag_max_ticks"}) {
    const auto v = jsonNumber(r.summary, k);
    ASSERT_TRUE(v.has_value()) << k << " missing from summary.json";
    std::cout << "can " << k << " = " << *v << "\n";
  }
}

TEST(BalanceHold, WallLeanIsHeldWithTheCommandedHandForces) {
  expectMultiContactHold("wall", 61);
}
TEST(BalanceHold, ChairSeatIsHeldWithTheCommandedHandForces) {
  expectMultiContactHold("chair", 63);
}

}  // namespace
