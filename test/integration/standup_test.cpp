// The stand-up through the real processes (issue 11): sim_bridge (Bullet) -> state_estimator ->
// dcm_planner (push, 3D-DCM switch, rise) -> cam_optimizer (CAM QP) -> wbc -> sim_bridge, started by the
// deploy launcher. Every verdict is computed here from the recordings against the simulator's ground
// truth (bridge.csv; CAN runs: the drive emulator's ground_truth.csv): what the controller believes
// (planner.csv, wbc.csv) is only used for the times it reports (command, switch, detach) and z_f.
//   upright and still = pelvis tilt < 5 deg, CoM height >= 95 % of z_f, CoM within 2 cm of (0, 0) in x/y,
//   |CoM velocity| < 2 cm/s; it must hold within 2.5 s of the command and for the 3 s after.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include <toro/model/model.hpp>

#include "harness.hpp"
#include "health_watcher.hpp"
#include "toro/core/robot_layout.hpp"

using namespace std::chrono_literals;
using namespace toro::test;

namespace {

constexpr double kWithin = 2.5;  // [s] after the command
constexpr double kHold = 3.0;    // [s]
constexpr double kMaxTilt = 5.0 * M_PI / 180.0;

const toro::model::Model& robot() {
  static const toro::model::Model m = toro::model::loadModelFromUrdfFile(TORO_URDF_PATH);
  return m;
}

struct StandUpFigures {
  double command = -1, switch_time = -1, detach = -1, zf = 0;
  int switch_cause = 0, detach_cause = 0;
  double upright_from = -1;   // [s] first time from which upright-and-still held kHold s
  double max_push_force = 0;  // [N] max |w_c^x| achieved by the QP in the push
  double max_push_speed = 0;  // [m/s] max |ẋ_c^x| (ground truth) in the push
  double max_push_accel = 0;  // [m/s^2] max |ẍ_c^x| (ground truth, 10 ms central difference) in the push
  double mass = 0;            // [kg] the robot's (the model's total mass: force = mass × CoM acceleration)
  double max_sole_slip = 0;   // [m] horizontal sole motion from the command on
  double max_sole_slip_time = -1;  // [s] when it was largest
  double max_sole_lift = 0;        // [m] sole height above its start
  std::size_t sole_contact_lost = 0, hand_touch_after_release = 0;
  std::size_t torque_violations = 0, wbc_not_ok = 0, cam_fallback_run = 0;
  double final_com_error = 0;
};

// Everything from the recordings; ticks are 1 ms, rows of bridge.csv are in tick order.
StandUpFigures figures(const ChainRun& r) {
  StandUpFigures f;
  const auto& m = robot();
  f.mass = m.total_mass;
  EXPECT_FALSE(r.planner.rows.empty()) << "no planner.csv in " << r.dir;
  if (r.planner.rows.empty() || r.bridge.rows.empty()) return f;
  const std::size_t last = r.planner.rows.size() - 1;
  f.command = r.planner.at(last, "command_time");
  f.switch_time = r.planner.at(last, "switch_time");
  f.detach = r.planner.at(last, "detach_time");
  f.zf = r.planner.at(last, "z_f");
  f.switch_cause = static_cast<int>(r.planner.at(last, "switch_cause"));
  f.detach_cause = static_cast<int>(r.planner.at(last, "detach_cause"));

  toro::model::Data data(m);
  Eigen::VectorXd q = toro::model::neutral(m);
  const int fr = m.findFrame("r_sole"), fl = m.findFrame("l_sole");
  Eigen::Vector3d sole0[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  bool have0 = false;
  std::map<long long, std::size_t> wbc_row;
  for (std::size_t i = 0; i < r.wbc.rows.size(); ++i) wbc_row[std::llround(r.wbc.at(i, "tick"))] = i;
  double run_start = -1;
  for (std::size_t i = 0; i < r.bridge.rows.size(); ++i) {
    const double t = r.bridge.at(i, "time");
    const char* base[7] = {"gt_base_x",  "gt_base_y",  "gt_base_z", "gt_base_qx",
                           "gt_base_qy", "gt_base_qz", "gt_base_qw"};
    for (int k = 0; k < 7; ++k) q[k] = r.bridge.at(i, base[k]);
    for (std::size_t j = 0; j < toro::kNumJoints; ++j)
      q[static_cast<Eigen::Index>(7 + j)] = r.bridge.at(i, "q_" + std::string(toro::kJointNames[j]));
    q.segment<4>(3).normalize();
    toro::model::forwardKinematics(m, data, q);
    const Eigen::Vector3d s[2] = {data.frame_pose[static_cast<std::size_t>(fr)].translation(),
                                  data.frame_pose[static_cast<std::size_t>(fl)].translation()};
    if (t >= f.command && f.command >= 0) {
      if (!have0) {
        sole0[0] = s[0];
        sole0[1] = s[1];
        have0 = true;
      }
      for (int k = 0; k < 2; ++k) {
        const double slip = (s[k] - sole0[k]).head<2>().norm();
        if (std::getenv("TORO_DEBUG_SLIP") && i % 100 == 0) {
          std::cout << "t " << t << " sole " << k << " d " << (s[k] - sole0[k]).transpose() << "\n";
        }
        if (slip > f.max_sole_slip) {
          f.max_sole_slip = slip;
          f.max_sole_slip_time = t;
        }
        f.max_sole_lift = std::max(f.max_sole_lift, s[k].z() - sole0[k].z());
      }
      f.sole_contact_lost +=
          r.bridge.at(i, "r_sole_contact") == 0.0 || r.bridge.at(i, "l_sole_contact") == 0.0;
    }
    // Hands off the environment after the release + the wbc's 0.1 s ramp + 0.2 s.
    if (f.detach >= 0 && t > f.detach + 0.3) {
      f.hand_touch_after_release +=
          r.bridge.at(i, "r_hand_contact") != 0.0 || r.bridge.at(i, "l_hand_contact") != 0.0;
    }
    // eq. (22): every applied torque within 75 % of the joint's effort.
    for (std::size_t j = 0; j < toro::kNumJoints; ++j) {
      const double tau = r.bridge.at(i, "tau_applied_" + std::string(toro::kJointNames[j]));
      f.torque_violations += std::abs(tau) > 0.75 * m.effort_limit[static_cast<Eigen::Index>(j)] * (1 + 1e-9);
    }
    const bool in_push = f.command >= 0 && t >= f.command && (f.switch_time < 0 || t < f.switch_time);
    if (in_push) {
      f.max_push_speed = std::max(f.max_push_speed, std::abs(r.bridge.at(i, "gt_com_vx")));
      // What the plant did, beside what the QP believes it commanded (max_push_force): the contact
      // forces Bullet applied, per tick, jump with its contact manifold; the CoM's acceleration over
      // 10 ms is their mean (m ẍ_c^x = Σ f^x, no other horizontal force acts).
      constexpr std::size_t kHalf = 5;
      if (i >= kHalf && i + kHalf < r.bridge.rows.size()) {
        const double dv = r.bridge.at(i + kHalf, "gt_com_vx") - r.bridge.at(i - kHalf, "gt_com_vx");
        const double dt = r.bridge.at(i + kHalf, "time") - r.bridge.at(i - kHalf, "time");
        if (dt > 0) f.max_push_accel = std::max(f.max_push_accel, std::abs(dv / dt));
      }
      const auto w = wbc_row.find(std::llround(r.bridge.at(i, "tick")));
      if (w != wbc_row.end())
        f.max_push_force = std::max(f.max_push_force, std::abs(r.wbc.at(w->second, "com_wrench_ach_fx")));
    }
    // Upright and still, from the ground truth.
    const double qx = q[3], qy = q[4];
    const double tilt = std::acos(std::clamp(1.0 - 2.0 * (qx * qx + qy * qy), -1.0, 1.0));
    const double vx = r.bridge.at(i, "gt_com_vx"), vy = r.bridge.at(i, "gt_com_vy"),
                 vz = r.bridge.at(i, "gt_com_vz");
    const double x = r.bridge.at(i, "gt_com_x"), y = r.bridge.at(i, "gt_com_y"),
                 z = r.bridge.at(i, "gt_com_z");
    const bool ok = f.command >= 0 && t >= f.command && f.zf > 0 && tilt < kMaxTilt && z >= 0.95 * f.zf &&
                    std::hypot(x, y) < 0.02 && std::sqrt(vx * vx + vy * vy + vz * vz) < 0.02;
    if (ok && run_start < 0) run_start = t;
    if (!ok) run_start = -1;
    if (run_start >= 0 && f.upright_from < 0 && t - run_start >= kHold - 1.5e-3) f.upright_from = run_start;
    if (i + 1 == r.bridge.rows.size()) f.final_com_error = std::sqrt(x * x + y * y + (z - f.zf) * (z - f.zf));
  }
  for (std::size_t i = 0; i < r.wbc.rows.size(); ++i) {
    const double st = r.wbc.at(i, "step_status");
    f.wbc_not_ok += st != 0.0 && st != 4.0;  // 4: before the estimate is valid (damping, no QP)
  }
  std::size_t run = 0;
  for (std::size_t i = 0; i < r.cam.rows.size(); ++i) {
    run = r.cam.at(i, "status") == 2.0 ? run + 1 : 0;  // MOTION_FALLBACK
    f.cam_fallback_run = std::max(f.cam_fallback_run, run);
  }
  return f;
}

void print(const std::string& what, const StandUpFigures& f) {
  std::cout << what << ": command " << f.command << " s, switch " << f.switch_time << " s (cause "
            << f.switch_cause << "), detach " << f.detach << " s (cause " << f.detach_cause
            << "), upright and still from " << f.upright_from << " s ("
            << (f.upright_from >= 0 ? f.upright_from - f.command : -1) << " s after the command), z_f "
            << f.zf << " m, max |w_c^x| push " << f.max_push_force << " N (" << f.max_push_force / f.mass
            << " m/s^2; ground truth max |xddot_c^x| " << f.max_push_accel
            << " m/s^2 = " << f.max_push_accel * f.mass << " N), max |xdot_c^x| push " << f.max_push_speed
            << " m/s, sole slip " << f.max_sole_slip * 1e3 << " mm (at " << f.max_sole_slip_time
            << " s), lift " << f.max_sole_lift * 1e3 << " mm, final CoM error " << f.final_com_error * 1e3
            << " mm, cam fallback run " << f.cam_fallback_run << "\n";
}

// The "Done when" of issue 11 for one run.
void expectStoodUp(const ChainRun& r, const StandUpFigures& f, bool by_condition = true) {
  ASSERT_GE(f.command, 0.0) << "the stand-up was never commanded (" << r.dir << ")";
  ASSERT_GT(f.switch_time, f.command) << r.dir;
  if (by_condition) {
    EXPECT_EQ(f.switch_cause, 1) << "the switch was not by condition (17) (" << r.dir << ")";
  }
  EXPECT_GE(f.detach, f.command) << "the hands were never released (" << r.dir << ")";
  ASSERT_GE(f.upright_from, 0.0) << "never upright and still for " << kHold << " s (" << r.dir << ")";
  EXPECT_LE(f.upright_from - f.command, kWithin) << r.dir;
  EXPECT_LT(f.max_sole_slip, 0.01) << "a sole slipped (" << r.dir << ")";
  // Lift: a sole never loses its contact (the simulator's manifold) and its centre never rises 1 cm (a
  // sole rocking on its heel or toe by 3 deg raises it 5 mm: measured up to 5.7 mm on the wall clock).
  EXPECT_LT(f.max_sole_lift, 0.01) << "a sole lifted (" << r.dir << ")";
  EXPECT_EQ(f.sole_contact_lost, 0u) << "a sole lost contact (" << r.dir << ")";
  EXPECT_EQ(f.hand_touch_after_release, 0u)
      << "a hand touched the environment after its release (" << r.dir << ")";
  EXPECT_EQ(f.torque_violations, 0u) << "torques beyond (22) (" << r.dir << ")";
  EXPECT_EQ(f.wbc_not_ok, 0u) << "wbc QP fallback/failure ticks (" << r.dir << ")";
  EXPECT_LE(f.cam_fallback_run, 10u) << "cam_optimizer fell back more than 10 ticks in a row (" << r.dir
                                     << ")";
  EXPECT_EQ(jsonNumber(r.summary, "safe_mode_ticks").value_or(-1), 0.0) << r.summary;
  // The run's report (deploy/report/standup_report.py: summary.json "standup" block and figures) reaches
  // the same verdict from the same recordings.
  Child report("/usr/bin/python3", {repoDir() + "/deploy/report/standup_report.py", r.dir, "--verdict"},
               r.dir + "/standup_report.out");
  const auto rc = report.wait(120s);
  EXPECT_TRUE(rc.has_value() && *rc == 0) << readFile(r.dir + "/standup_report.out");
  const std::string summary = readFile(r.dir + "/summary.json");
  EXPECT_NE(summary.find("\"success\": true"), std::string::npos) << summary;
  const auto reported = jsonNumber(summary, "time_to_upright_s");
  ASSERT_TRUE(reported.has_value()) << summary;
  EXPECT_NEAR(*reported, f.upright_from - f.command, 2e-3) << summary;
}

int ticksFor(double command = 0.1) {
  return static_cast<int>(std::lround((command + kWithin + kHold + 0.3) * 1000));
}

// A lockstep stand-up in `scenario` (run folder standup_<scenario>): every tick recorded, and the robot
// stood up as expectStoodUp checks. Commanded at the scenario file's start time, or at
// $TORO_STANDUP_START_S [s] of sim time (the knob of test/campaigns/standup_start_sweep.sh).
void expectLockstepStandUp(const std::string& scenario, int domain_salt) {
  const std::optional<double> start = envNumber("TORO_STANDUP_START_S", 0.05, 60.0);
  const int ticks = start ? ticksFor(*start) : ticksFor();
  std::vector<std::string> extra;
  if (start) extra = {"--set", "standup_start=" + std::to_string(*start)};
  const ChainRun r = runChain("standup_" + scenario, domain_salt, scenario, ticks, extra);
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(ticks)) << r.dir;
  const StandUpFigures f = figures(r);
  print(scenario + " lockstep", f);
  expectStoodUp(r, f);
}

TEST(StandUpLockstep, WallLeanWithBothHands) {
  expectLockstepStandUp("wall", 81);
}

TEST(StandUpLockstep, ChairWithHandsOnTheArmrests) {
  expectLockstepStandUp("chair", 83);
}

TEST(StandUpLockstep, HardwareLikeWithFiftyNewtonHands) {
  expectLockstepStandUp("hardware_like", 85);
}

// On the wall clock (realtime mode) with the relaxed supervision of the balance realtime test (a 100 ms
// DDS deadline, a 100-tick command watchdog) and, as on the robot PC, real-time scheduling: the profile's
// SCHED_FIFO priorities and mlockall (--set realtime_scheduling=on; where the system refuses, the run goes
// on with a warning). Measured on the 2-core machine: without it the chain missed ~40 % of the ticks
// (command lag up to 11 ticks), the switch came 15-70 ms late on stale estimates and one run in three slid
// a sole 12-13 mm; under SCHED_FIFO 5-9 % missed ticks, the switch within 5 ms of lockstep's.
TEST(StandUpRealtime, WallLeanOnTheWallClock) {
  const std::string qos = freshDir("standup_realtime_qos") + "/qos.xml";
  ASSERT_GT(writeQosWithRealtimeDeadline(qos, 100'000'000), 0);
  const ChainRun r = runChain(
      "standup_wall_realtime", 87, "wall", ticksFor(),
      {"--set", "realtime_max_lag=100", "--set", "qos_file=" + qos, "--set", "realtime_scheduling=on"},
      "realtime", 180s);
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(ticksFor())) << r.dir;
  const StandUpFigures f = figures(r);
  print("wall realtime", f);
  expectStoodUp(r, f);
  for (const char* k : {"missed_ticks", "latency_us_p50", "latency_us_p99", "command_lag_max_ticks"}) {
    std::cout << "wall realtime " << k << " = " << jsonNumber(r.summary, k).value_or(-1) << "\n";
  }
}

// Through the CAN path: hw_bridge on the robot's five user-space CAN FD buses, the drive emulator playing
// the drives and sensors on the same Bullet world; the emulated plan's stretched cycle and the relaxed
// supervision of the CAN balance test (this 2-core machine cannot run the CAN path at 1 kHz).
TEST(StandUpCan, WallLeanThroughTheCanBuses) {
  const std::string qos = freshDir("standup_can_qos") + "/qos.xml";
  ASSERT_GT(writeQosWithRealtimeDeadline(qos, 200'000'000), 0);
  const ChainRun r = runChain("standup_wall_can", 89, "wall", ticksFor(),
                              {"--set", "bridge=can", "--set",
                               "bus_file=" + repoDir() + "/hw_bridge/canopen/config/toro_buses_emulated.yaml",
                               "--set", "realtime_max_lag=100", "--set", "qos_file=" + qos},
                              "realtime", 240s);
  ASSERT_GT(r.bridge.rows.size(), static_cast<std::size_t>(ticksFor() - 100)) << r.dir;
  ASSERT_FALSE(r.truth.rows.empty()) << "no ground truth from the drive emulator (" << r.dir << ")";
  const StandUpFigures f = figures(r);
  print("wall can", f);
  expectStoodUp(r, f);
}

// The stand-up commanded by an operator (toro_topic request start_standup) instead of a configured time;
// a second start while the stand-up runs and a malformed start (a push body on a start) are refused and
// counted by the planner, never acted on.
TEST(StandUpOperator, StartedByARequestRefusedWhileRunning) {
  constexpr int kTicks = 12000;
  constexpr int kSalt = 91;
  const std::string domain = std::to_string(uniqueDomain(kSalt));
  const std::string qos = repoDir() + "/deploy/qos/toro_qos.xml";
  auto request = [&](const std::vector<std::string>& extra, const std::string& log) {
    // --readers 5: sent as soon as the five processes subscribe (they all do by the time the chain ticks).
    std::vector<std::string> args{"--domain", domain,          "--qos",     qos,
                                  "request",  "start_standup", "--readers", "5"};
    args.insert(args.end(), extra.begin(), extra.end());
    Child c(binDir() + "/toro_topic", args, freshDir("standup_operator_req") + "/" + log);
    c.wait(20s);
  };
  std::thread operator_thread([&] {
    // Request early in the wall hold, once the chain holds: after tick 300, sent as soon as toro_topic
    // matched the five processes (~0.3-0.6 s of wall clock), so it lands at about 0.4-1.0 s of sim time
    // whatever this machine's speed (after tick 500 plus toro_topic's 1.5 s quiet window it landed at
    // 2.4 s once the chain ran at ~1400 ticks/s). Until the wall's f_z weight of 0.5 (wbc wall.yaml) the
    // stand-up itself depended on the tick it was commanded at: about 1 start tick in 10 (0.434 s among
    // them, seen here in CI) slid a sole 11.5-15 mm (README, "Known margins").
    HealthWatcher watch("standup_operator_test", std::stoi(domain));
    watch.waitFor([&] { return watch.get("sim_bridge") && watch.get("sim_bridge")->last_tick() > 300; }, 60s);
    request({}, "start.out");
    std::this_thread::sleep_for(1s);
    request({}, "again.out");
    request({"--body", "pelvis"}, "malformed.out");
  });
  const ChainRun r = runChain("standup_operator", kSalt, "wall", kTicks, {"--set", "standup_start=-1"});
  operator_thread.join();
  const StandUpFigures f = figures(r);
  print("wall operator", f);
  ASSERT_GT(f.command, 0.2) << "the stand-up started before the request (" << r.dir << ")";
  ASSERT_LT(f.command + kWithin + kHold, kTicks * 1e-3) << "the request came too late to judge the run";
  expectStoodUp(r, f);
  const HealthReport h = readHealthReport(r.dir, "dcm_planner");
  ASSERT_TRUE(h.found) << r.dir;
  EXPECT_NE(h.message.find("refused starts 1"), std::string::npos) << h.message;
  EXPECT_NE(h.message.find("malformed requests 1"), std::string::npos) << h.message;
}

}  // namespace
