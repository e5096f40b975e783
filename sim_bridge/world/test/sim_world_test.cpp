// toro_sim_world physics tests. Horizons are short where the property shows early (see each test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>

#include <LinearMath/btAlignedAllocator.h>

#include "test_support.hpp"
#include "toro/sim/bullet_world_plant.hpp"

// Counts operator new calls while enabled (read() must not allocate).
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace
void* operator new(std::size_t n) {
  if (g_count_allocations) ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
// Bullet allocates through btAlignedAlloc: count those too.
thread_local long g_bullet_allocations = 0;
void* countingBulletAlloc(std::size_t n) {
  if (g_count_allocations) ++g_bullet_allocations;
  return std::malloc(n);
}
void countingBulletFree(void* p) {
  std::free(p);
}

namespace toro::sim {
namespace {

namespace tm = toro::model;
using test::PostureHoldController;
using test::shippedPhysics;
using test::shippedScenario;

constexpr int kRSole = 0, kLSole = 1, kRHand = 2, kLHand = 3;

Eigen::Vector3d e(const toro::Vec3& v) {
  return {v.x, v.y, v.z};
}

struct Sim {
  std::unique_ptr<BulletWorldPlant> plant;
  Eigen::VectorXd q, v;
  std::vector<double> tau;
  SensorReadout s;
  GroundTruthReadout gt;
  explicit Sim(std::unique_ptr<BulletWorldPlant> p) : plant(std::move(p)) {
    q.resize(plant->model().nq);
    v.resize(plant->model().nv);
    tau.assign(plant->numJoints(), 0.0);
    plant->sizeReadout(s);
    plant->state(q, v);
  }
  void step() {
    plant->step(tau);
    plant->state(q, v);
    plant->read(s);
    plant->readGroundTruth(gt);
  }
};

// How far the farthest frame moved, and which one.
struct FrameDrift {
  double distance = 0;
  std::string frame;
};

// Runs `ticks` ticks with `ctl` holding the posture; returns the drift of the frames from the plant's
// initial configuration.
FrameDrift holdPosture(Sim& sim, PostureHoldController& ctl, int ticks) {
  const tm::Model& m = sim.plant->model();
  tm::Data d0(m), d1(m);
  tm::forwardKinematics(m, d0, sim.plant->initialConfiguration());
  for (int k = 0; k < ticks; ++k) {
    ctl.compute(sim.q, sim.v, sim.tau);
    sim.step();
  }
  tm::forwardKinematics(m, d1, sim.q);
  FrameDrift drift;
  for (std::size_t f = 0; f < m.frames.size(); ++f) {
    const double moved = (d1.frame_pose[f].translation() - d0.frame_pose[f].translation()).norm();
    if (moved > drift.distance) {
      drift.distance = moved;
      drift.frame = m.frames[f].name;
    }
  }
  return drift;
}

PhysicsConfig noGravity() {
  PhysicsConfig p = shippedPhysics();
  p.gravity.setZero();
  p.default_joint_friction = JointFriction{};  // friction is internal too, but keep the check about joints
  return p;
}

TEST(SimWorld, SameScenarioAndTorquesGiveBitIdenticalReadouts) {
  // 300 ticks with noise on every sensor and a torque sequence that varies (0.3 s is enough for contacts
  // to make and break and the noise generator to be exercised).
  PhysicsConfig phys = shippedPhysics();
  phys.noise.joint_position_noise = 1e-4;
  phys.noise.imu.gyro_noise = 1e-3;
  phys.noise.imu.accel_noise = 1e-2;
  phys.noise.imu.orientation_noise = 1e-3;
  phys.noise.wrench_force_noise = 0.5;
  auto run = [&] {
    Sim sim(makeBulletWorldPlant(shippedScenario("stand"), phys));
    std::vector<SensorReadout> out;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-20.0, 20.0);
    for (int k = 0; k < 300; ++k) {
      for (auto& t : sim.tau) t = u(rng);
      sim.step();
      out.push_back(sim.s);
    }
    return out;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  bool any_noise = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(0, std::memcmp(a[k].joint_position.data(), b[k].joint_position.data(),
                             a[k].joint_position.size() * 8));
    ASSERT_EQ(0, std::memcmp(a[k].joint_velocity.data(), b[k].joint_velocity.data(),
                             a[k].joint_velocity.size() * 8));
    ASSERT_EQ(0,
              std::memcmp(a[k].joint_torque.data(), b[k].joint_torque.data(), a[k].joint_torque.size() * 8));
    ASSERT_EQ(0, std::memcmp(&a[k].imu_orientation, &b[k].imu_orientation, sizeof(Quat)));
    ASSERT_EQ(0, std::memcmp(&a[k].imu_angular_velocity, &b[k].imu_angular_velocity, sizeof(Vec3)));
    ASSERT_EQ(0, std::memcmp(&a[k].imu_linear_acceleration, &b[k].imu_linear_acceleration, sizeof(Vec3)));
    ASSERT_EQ(
        0, std::memcmp(a[k].contact_wrench.data(), b[k].contact_wrench.data(), sizeof(a[k].contact_wrench)));
    ASSERT_EQ(a[k].in_contact, b[k].in_contact);
    any_noise = any_noise || a[k].contact_wrench[0].force.x != 0.0;
  }
  EXPECT_TRUE(any_noise);
}

TEST(SimWorld, ZeroTorquesCollapseWithoutEnergyGainOrExplosion) {
  // 2 s: the robot falls from standing onto the floor. Joint friction and the joint limits dissipate;
  // contacts with restitution 0 must not inject energy.
  Sim sim(makeBulletWorldPlant(shippedScenario("stand"), shippedPhysics()));
  const tm::Model& m = sim.plant->model();
  tm::Data d(m);
  const double e0 = test::totalEnergy(m, d, sim.q, sim.v);
  double max_gain = 0, max_speed = 0, max_joint_speed = 0;
  for (int k = 0; k < 2000; ++k) {
    sim.step();
    max_gain = std::max(max_gain, test::totalEnergy(m, d, sim.q, sim.v) - e0);
    max_speed = std::max(max_speed, sim.v.head<3>().norm());
    max_joint_speed = std::max(max_joint_speed, sim.v.tail(m.njoints).cwiseAbs().maxCoeff());
  }
  const double e_end = test::totalEnergy(m, d, sim.q, sim.v);
  EXPECT_LT(max_gain, 1.0) << "J";                        // vs ~760 J of potential energy at the start
  EXPECT_LT(e_end, e0 - 100.0) << "it must have fallen";  // the CoM dropped by more than 0.13 m
  EXPECT_LT(max_speed, 5.0);                              // free fall from 1 m: ~4.4 m/s at most
  EXPECT_LT(max_joint_speed, 50.0);                       // light wrists hitting the floor
  EXPECT_TRUE(sim.q.allFinite());
  EXPECT_GT(sim.q(2), 0.0);  // still above the floor
}

struct MomentumRun {
  double max_lin = 0, max_ang = 0;  // max |linear|, |angular| centroidal momentum
  double max_lin_ratio = 0;         // max |p| / sqrt(2 M KE): fraction of the motion that is net translation
  double max_joint_speed = 0;
};

MomentumRun runFreeFloatingWithJointTorques(int substeps) {
  PhysicsConfig phys = noGravity();
  phys.substeps = substeps;
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), phys));
  const tm::Model& m = sim.plant->model();
  tm::Data d(m);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MomentumRun r;
  for (int k = 0; k < 500; ++k) {
    if (k % 50 == 0)
      for (std::size_t j = 0; j < sim.tau.size(); ++j)
        sim.tau[j] = 0.02 * m.effort_limit(static_cast<int>(j)) * u(rng);
    sim.step();
    tm::forwardKinematics(m, d, sim.q, sim.v);
    tm::computeCentroidalMapTimeVariation(m, d);
    const double ke = tm::kineticEnergy(m, d);
    r.max_lin = std::max(r.max_lin, d.hg.head<3>().norm());
    r.max_ang = std::max(r.max_ang, d.hg.tail<3>().norm());
    if (ke > 1e-6)
      r.max_lin_ratio = std::max(r.max_lin_ratio, d.hg.head<3>().norm() / std::sqrt(2 * m.total_mass * ke));
    r.max_joint_speed = std::max(r.max_joint_speed, sim.v.tail(m.njoints).cwiseAbs().maxCoeff());
  }
  return r;
}

TEST(SimWorld, FreeFloatingRobotConservesMomentumUnderJointTorques) {
  // No gravity, no ground, 0.5 s of random joint torques (internal forces only). Bullet integrates
  // positions after velocities (semi-implicit Euler), so the momentum evaluated at the new configuration
  // carries an O(dt |v|^2) discretisation error; an external force leaking in (a bug) would not shrink
  // with the step. Checked: the error is a tiny fraction of the motion, and 4x smaller steps make it
  // about 4x smaller.
  const MomentumRun coarse = runFreeFloatingWithJointTorques(2);
  const MomentumRun fine = runFreeFloatingWithJointTorques(8);
  EXPECT_GT(coarse.max_joint_speed, 1.0) << "the torques must actually move the robot";
  EXPECT_LT(coarse.max_lin_ratio, 1e-2);
  EXPECT_LT(fine.max_lin, 0.4 * coarse.max_lin) << coarse.max_lin << " -> " << fine.max_lin << " kg m/s";
  EXPECT_LT(fine.max_ang, 0.4 * coarse.max_ang) << coarse.max_ang << " -> " << fine.max_ang << " kg m^2/s";
  EXPECT_GT(fine.max_lin, 0.1 * coarse.max_lin) << "O(dt), not a solver artefact";
  std::printf("momentum: 2 substeps |p| %.3e |L| %.3e (ratio %.2e), 8 substeps |p| %.3e |L| %.3e\n",
              coarse.max_lin, coarse.max_ang, coarse.max_lin_ratio, fine.max_lin, fine.max_ang);
}

TEST(SimWorld, PushOnTheFreeFloatingPelvisGivesImpulseFt) {
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), noGravity()));
  const tm::Model& m = sim.plant->model();
  tm::Data d(m);
  EXPECT_FALSE(sim.plant->startPush("no_such_link", Vec3{1, 0, 0}, 0.1));
  EXPECT_FALSE(sim.plant->startPush("pelvis", Vec3{NAN, 0, 0}, 0.1));
  EXPECT_FALSE(sim.plant->startPush("pelvis", Vec3{1, 0, 0}, -1.0));
  ASSERT_TRUE(sim.plant->startPush("pelvis", Vec3{100.0, 0.0, 0.0}, 0.1));
  for (int k = 0; k < 100; ++k) {
    sim.step();
    EXPECT_NEAR(sim.gt.external_force.x, 100.0, 1e-12) << k;
  }
  for (int k = 0; k < 50; ++k) sim.step();
  EXPECT_EQ(sim.gt.external_force.x, 0.0);
  tm::forwardKinematics(m, d, sim.q, sim.v);
  tm::computeCentroidalMapTimeVariation(m, d);
  EXPECT_NEAR(d.hg(0), 10.0, 0.2) << "F t = 100 N * 0.1 s";
  EXPECT_NEAR(d.hg(1), 0.0, 0.05);
  EXPECT_NEAR(d.hg(2), 0.0, 0.05);
  EXPECT_NEAR(e(sim.gt.com_velocity).x(), 10.0 / m.total_mass, 0.003);
}

TEST(SimWorld, PdGravityCompensationHoldsTheStandingPostureAndSolesCarryTheWeight) {
  // 10 s of standing; the sole wrenches are averaged over the last 0.5 s.
  Sim sim(makeBulletWorldPlant(shippedScenario("stand"), shippedPhysics()));
  const tm::Model& m = sim.plant->model();
  PostureHoldController ctl(m, sim.plant->initialConfiguration(), {{"r_sole"}, {"l_sole"}});
  const Eigen::Vector3d p0 = sim.q.head<3>();
  double max_dev = 0;
  Eigen::Vector3d f_sum = Eigen::Vector3d::Zero(), f_sum_world = Eigen::Vector3d::Zero();
  int n = 0;
  for (int k = 0; k < 10000; ++k) {
    ctl.compute(sim.q, sim.v, sim.tau);
    sim.step();
    max_dev = std::max(max_dev, (sim.q.head<3>() - p0).norm());
    if (k >= 9500) {
      // Soles are flat: their frame z is vertical, so the frame normal force is the vertical force.
      f_sum += e(sim.s.contact_wrench[kRSole].force) + e(sim.s.contact_wrench[kLSole].force);
      f_sum_world +=
          e(sim.gt.contact_wrench_world[kRSole].force) + e(sim.gt.contact_wrench_world[kLSole].force);
      ++n;
      EXPECT_TRUE(sim.s.in_contact[kRSole] && sim.s.in_contact[kLSole]);
      EXPECT_FALSE(sim.s.in_contact[kRHand] || sim.s.in_contact[kLHand]);
    }
  }
  EXPECT_LT(max_dev, 0.01) << "pelvis moved";
  const double weight = m.total_mass * 9.81;
  EXPECT_NEAR(m.total_mass, 79.2, 1e-9);
  EXPECT_NEAR(f_sum.z() / n, weight, 0.01 * weight);
  EXPECT_NEAR(f_sum_world.z() / n, weight, 0.01 * weight);
  EXPECT_LT(std::abs(f_sum_world.x() / n) + std::abs(f_sum_world.y() / n), 0.01 * weight);
  // IMU at rest: specific force = -g in IMU axes (magnitude g), no rotation.
  EXPECT_NEAR(e(sim.s.imu_linear_acceleration).norm(), 9.81, 0.05);
  EXPECT_LT(e(sim.s.imu_angular_velocity).norm(), 1e-3);
}

TEST(SimWorld, WallScenarioSpawnsAtRestWithBothHandsOnTheWall) {
  // 0.2 s holding the IK posture.
  Sim sim(makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics()));
  const tm::Model& m = sim.plant->model();
  const ScenePlacement& pl = sim.plant->placement();
  ASSERT_TRUE(pl.has_wall);
  EXPECT_NEAR(pl.wall_x, 0.94, 1e-4) << "hand sphere centres at x = 0.9, radius 0.04";
  EXPECT_GT(pl.min_clearance, -1e-4);
  // Stiffer arms: the elbows carry the lean near their 40 N m limit.
  PostureHoldController ctl(m, sim.plant->initialConfiguration(),
                            {{"r_sole"},
                             {"l_sole"},
                             {"r_hand_contact", -Eigen::Vector3d::UnitX()},
                             {"l_hand_contact", -Eigen::Vector3d::UnitX()}},
                            50.0);
  const FrameDrift drift = holdPosture(sim, ctl, 200);
  EXPECT_LT(drift.distance, 0.005) << "m, " << drift.frame;
  for (int c : {kRSole, kLSole, kRHand, kLHand}) EXPECT_TRUE(sim.s.in_contact[c]) << kContactNames[c];
  for (int c : {kRHand, kLHand}) {
    // The wall pushes the hand back (-x), in world axes.
    EXPECT_LT(sim.gt.contact_wrench_world[c].force.x, -1.0) << kContactNames[c];
  }
}

TEST(SimWorld, ChairScenarioSpawnsSeatedAtRestWithHandsOnTheArmrests) {
  // 0.2 s holding the IK posture, with the seat raised until it touches the robot (the shipped scenario
  // lowers it by 4.6 mm so that the controller's contacts carry the robot; here the seat's contact
  // placement itself is checked).
  ScenarioConfig seated = shippedScenario("chair");
  seated.scene.chair.seat_at_contact = true;
  Sim sim(makeBulletWorldPlant(seated, shippedPhysics()));
  const tm::Model& m = sim.plant->model();
  const ScenePlacement& pl = sim.plant->placement();
  ASSERT_TRUE(pl.has_chair);
  EXPECT_NEAR(pl.armrest_top[0], 0.80, 1e-4);
  EXPECT_NEAR(pl.armrest_top[1], 0.80, 1e-4);
  EXPECT_GT(pl.seat_top, 0.4);
  EXPECT_LT(pl.seat_top, 0.62);
  EXPECT_GT(pl.min_clearance, -1e-4);
  // Seat support enters the gravity distribution as point forces at the hip points (thigh frames).
  PostureHoldController ctl(
      m, sim.plant->initialConfiguration(),
      {{"r_sole"}, {"l_sole"}, {"r_hand_contact"}, {"l_hand_contact"}, {"r_thigh"}, {"l_thigh"}});
  const FrameDrift drift = holdPosture(sim, ctl, 200);
  EXPECT_LT(drift.distance, 0.005) << "m, " << drift.frame;
  double contact_z = 0;
  for (int c = 0; c < 4; ++c) contact_z += sim.gt.contact_wrench_world[c].force.z;
  const double seat_force = m.total_mass * 9.81 - contact_z;  // what the seat carries (the robot is at rest)
  EXPECT_GT(seat_force, 100.0) << "the seat must carry part of the weight";
  for (int c : {kRSole, kLSole, kRHand, kLHand}) {
    EXPECT_TRUE(sim.s.in_contact[c]) << kContactNames[c];
    EXPECT_GT(sim.gt.contact_wrench_world[c].force.z, 1.0) << kContactNames[c];
  }
}

TEST(SimWorld, ReadoutsDoNotAllocateAndStandingStepsDoNotAfterWarmUp) {
  btAlignedAllocSetCustom(countingBulletAlloc, countingBulletFree);
  Sim sim(makeBulletWorldPlant(shippedScenario("stand"), shippedPhysics()));
  for (int k = 0; k < 100; ++k) sim.step();
  g_allocations = 0;
  g_count_allocations = true;
  for (int k = 0; k < 100; ++k) {
    sim.plant->read(sim.s);
    sim.plant->readGroundTruth(sim.gt);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0) << "read";
  EXPECT_EQ(g_bullet_allocations, 0) << "read";
  // step(): our code allocates nothing (operator new and Eigen); Bullet 3.24's stepSimulation itself makes
  // a few short-lived btAlignedAlloc calls per physics step (local scratch arrays), reported here.
  g_allocations = 0;
  g_bullet_allocations = 0;
  g_count_allocations = true;
  for (int k = 0; k < 100; ++k) sim.plant->step(sim.tau);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0) << "step, operator new";
  std::printf("btAlignedAlloc calls inside Bullet per control tick: %.2f\n", g_bullet_allocations / 100.0);
  btAlignedAllocSetCustom(nullptr, nullptr);
  // The readout is a copy of the state after the last step: reading twice gives the same values.
  sim.plant->read(sim.s);
  SensorReadout again;
  sim.plant->sizeReadout(again);
  sim.plant->read(again);
  EXPECT_EQ(0, std::memcmp(again.joint_position.data(), sim.s.joint_position.data(),
                           8 * again.joint_position.size()));
  EXPECT_NEAR(sim.plant->time(), 0.200, 1e-15);
  EXPECT_EQ(sim.plant->numJoints(), 27u);
  EXPECT_DOUBLE_EQ(sim.plant->effortLimits()[3], 165.0);  // r_knee
}

TEST(SimWorld, TorquesAreClampedToTheEffortLimitsAndMeasuredAsApplied) {
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), noGravity()));
  std::fill(sim.tau.begin(), sim.tau.end(), 1e4);
  sim.tau[0] = NAN;
  sim.step();
  EXPECT_EQ(sim.s.joint_torque[0], 0.0) << "non-finite torque -> 0";
  for (std::size_t j = 1; j < sim.tau.size(); ++j)
    EXPECT_EQ(sim.s.joint_torque[j], sim.plant->effortLimits()[j]);
}

TEST(SimWorld, HardwareLikeScenarioPlacesTheWallAtTheHands) {
  auto plant = makeBulletWorldPlant(shippedScenario("hardware_like"), shippedPhysics());
  EXPECT_NEAR(plant->placement().wall_x, 0.69, 1e-4);
  EXPECT_GT(plant->placement().min_clearance, -1e-4);
}

// ---- WorldOverrides (sim_bridge --set start_com_dx= mass_scale= com_offset= friction= sensor_noise=) ----

TEST(SimWorldOverrides, StartComDxShiftsTheSpawnCoMAndKeepsTheHandsAndTheWall) {
  const auto nominal = makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics());
  WorldOverrides o;
  o.start_com_dx = -0.05;
  const auto shifted = makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics(), o);
  const tm::Model& m = shifted->model();
  tm::Data d0(m), d1(m);
  tm::forwardKinematics(m, d0, nominal->initialConfiguration());
  tm::forwardKinematics(m, d1, shifted->initialConfiguration());
  const Eigen::Vector3d c0 = tm::centerOfMass(m, d0), c1 = tm::centerOfMass(m, d1);
  EXPECT_NEAR(c0.x(), 0.251, 1e-5);
  EXPECT_NEAR(c1.x(), 0.251 - 0.05, 1e-5);
  EXPECT_NEAR(c1.y(), c0.y(), 1e-5);
  for (const char* f : {"r_hand_contact", "l_hand_contact", "r_sole", "l_sole"}) {
    const auto i = static_cast<std::size_t>(m.frameId(f));
    EXPECT_LT((d1.frame_pose[i].translation() - d0.frame_pose[i].translation()).norm(), 1e-5) << f;
  }
  EXPECT_NEAR(shifted->placement().wall_x, nominal->placement().wall_x, 1e-5);
  EXPECT_NE(shifted->describe().find("start CoM x target shifted by -0.05 m"), std::string::npos);
}

TEST(SimWorldOverrides, MassScaleReachesBullet) {
  // Free floating, no gravity: 100 N x 0.1 s on the pelvis gives the CoM F t / (s M); the CoM velocity of
  // the truth does not depend on a uniform mass scale, so this shows Bullet's bodies are scaled.
  WorldOverrides o;
  o.mass_scale = 1.2;
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), noGravity(), o));
  EXPECT_NEAR(sim.plant->model().total_mass, 1.2 * 79.2, 1e-9);
  ASSERT_TRUE(sim.plant->startPush("pelvis", Vec3{100.0, 0.0, 0.0}, 0.1));
  for (int k = 0; k < 150; ++k) sim.step();
  EXPECT_NEAR(e(sim.gt.com_velocity).x(), 10.0 / (1.2 * 79.2), 0.003);
}

struct ComDrift {
  double simulated = 0;  // max |CoM(t) - CoM(0)|, ground truth (simulated model)
  double nominal = 0;    // the same with the CoM computed by the nominal (URDF) model
  double offset = 0;     // |simulated CoM - nominal CoM| at spawn
};

ComDrift comDriftUnderJointTorques(const Eigen::Vector3d& com_offset) {
  WorldOverrides o;
  o.com_offset = com_offset;
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), noGravity(), o));
  const tm::Model nominal = tm::loadModelFromUrdfFile(shippedScenario("free_floating").urdf_path);
  const tm::Model& m = sim.plant->model();
  for (std::size_t b = 0; b < m.body_com.size(); ++b)
    EXPECT_LT((m.body_com[b] - nominal.body_com[b] - com_offset).norm(), 1e-15) << b;
  tm::Data dn(nominal);
  tm::forwardKinematics(nominal, dn, sim.q);
  sim.plant->readGroundTruth(sim.gt);
  const Eigen::Vector3d cn0 = tm::centerOfMass(nominal, dn), c0 = e(sim.gt.com_position);
  ComDrift r;
  r.offset = (c0 - cn0).norm();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    if (k % 50 == 0)
      for (std::size_t j = 0; j < sim.tau.size(); ++j)
        sim.tau[j] = 0.02 * m.effort_limit(static_cast<int>(j)) * u(rng);
    sim.step();
    tm::forwardKinematics(nominal, dn, sim.q);
    r.simulated = std::max(r.simulated, (e(sim.gt.com_position) - c0).norm());
    r.nominal = std::max(r.nominal, (tm::centerOfMass(nominal, dn) - cn0).norm());
  }
  return r;
}

TEST(SimWorldOverrides, ComOffsetReachesBulletAndTheGroundTruth) {
  // Free floating, no gravity, 0.3 s of random joint torques: the CoM stays put (momentum conservation)
  // up to the integrator's O(dt) error, which holds only if Bullet and the ground truth share the shifted
  // CoMs; the CoM computed with the nominal (URDF) model drifts by millimetres as the links rotate.
  const ComDrift ref = comDriftUnderJointTorques(Eigen::Vector3d::Zero());
  const ComDrift r = comDriftUnderJointTorques(Eigen::Vector3d(0.03, -0.02, 0.04));
  std::printf(
      "com_offset: CoM drift %.2e m (simulated model; %.2e m without offset), %.2e m (nominal model)\n",
      r.simulated, ref.simulated, r.nominal);
  EXPECT_EQ(ref.offset, 0.0);
  EXPECT_GT(r.offset, 0.01) << "the simulated CoM is not the nominal one";
  EXPECT_LT(r.simulated, 2.0 * ref.simulated + 1e-5);
  EXPECT_GT(r.nominal, 10.0 * r.simulated);
}

// Largest x displacement of the right sole over 0.4 s of standing under the PD hold, pushed at the right
// foot by 120 N in +x for 0.2 s from 0.1 s (half the weight on each sole: mu 0.1 holds ~39 N).
double rightSoleSlide(const WorldOverrides& o) {
  Sim sim(makeBulletWorldPlant(shippedScenario("stand"), shippedPhysics(), o));
  const tm::Model& m = sim.plant->model();
  PostureHoldController ctl(m, sim.plant->initialConfiguration(), {{"r_sole"}, {"l_sole"}});
  tm::Data d(m);
  const auto sole = static_cast<std::size_t>(m.frameId("r_sole"));
  tm::forwardKinematics(m, d, sim.q);
  const double x0 = d.frame_pose[sole].translation().x();
  double slide = 0;
  for (int k = 0; k < 400; ++k) {
    if (k == 100) {
      EXPECT_TRUE(sim.plant->startPush("r_foot", Vec3{120.0, 0.0, 0.0}, 0.2));
    }
    ctl.compute(sim.q, sim.v, sim.tau);
    sim.step();
    tm::forwardKinematics(m, d, sim.q);
    slide = std::max(slide, std::abs(d.frame_pose[sole].translation().x() - x0));
  }
  return slide;
}

TEST(SimWorldOverrides, GroundFrictionOverrideLetsTheFootSlideOrHoldsIt) {
  WorldOverrides slippery, sticky;
  slippery.ground_friction = 0.1;
  sticky.ground_friction = 2.0;
  const double slide_slippery = rightSoleSlide(slippery), slide_sticky = rightSoleSlide(sticky);
  std::printf("friction: right sole moved %.4f m (mu 0.1), %.4f m (mu 2)\n", slide_slippery, slide_sticky);
  EXPECT_GT(slide_slippery, 0.01);
  EXPECT_LT(slide_sticky, 0.002);
}

TEST(SimWorldOverrides, SensorNoiseScalesTheReferenceLevel) {
  // Free floating at rest without gravity or torques: every readout minus the (constant) truth is noise.
  WorldOverrides o;
  o.sensor_noise_scale = 3.0;
  Sim sim(makeBulletWorldPlant(shippedScenario("free_floating"), noGravity(), o));
  const SensorNoise ref = referenceSensorNoise();
  const tm::Model& m = sim.plant->model();
  double sq_q = 0, sq_qd = 0, sq_gyro = 0, sq_acc = 0;
  int n_joint = 0, n_imu = 0;
  for (int k = 0; k < 400; ++k) {
    sim.step();
    for (int j = 0; j < m.njoints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      sq_q += std::pow(sim.s.joint_position[i] - sim.q(m.jointIdxQ(j)), 2);
      sq_qd += std::pow(sim.s.joint_velocity[i] - sim.v(m.jointIdxV(j)), 2);
      ++n_joint;
    }
    sq_gyro += e(sim.s.imu_angular_velocity).squaredNorm();
    sq_acc += e(sim.s.imu_linear_acceleration).squaredNorm();
    n_imu += 3;
  }
  EXPECT_NEAR(std::sqrt(sq_q / n_joint), 3.0 * ref.joint_position_noise,
              0.05 * 3.0 * ref.joint_position_noise);
  EXPECT_NEAR(std::sqrt(sq_qd / n_joint), 3.0 * ref.joint_velocity_noise,
              0.05 * 3.0 * ref.joint_velocity_noise);
  EXPECT_NEAR(std::sqrt(sq_gyro / n_imu), 3.0 * ref.imu.gyro_noise, 0.1 * 3.0 * ref.imu.gyro_noise);
  EXPECT_NEAR(std::sqrt(sq_acc / n_imu), 3.0 * ref.imu.accel_noise, 0.1 * 3.0 * ref.imu.accel_noise);
}

TEST(SimWorldOverrides, ZeroSensorNoiseAndUnitScalesGiveTheDefaultReadoutsBitForBit) {
  // mass_scale 1, com_offset 0, start_com_dx 0 are the defaults; sensor_noise 0 x the reference is no
  // noise, like the shipped physics.yaml.
  WorldOverrides o;
  o.sensor_noise_scale = 0.0;
  Sim a(makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics()));
  Sim b(makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics(), o));
  for (int k = 0; k < 100; ++k) {
    a.step();
    b.step();
    ASSERT_EQ(0, std::memcmp(a.q.data(), b.q.data(), sizeof(double) * static_cast<std::size_t>(a.q.size())));
    ASSERT_EQ(0, std::memcmp(a.s.joint_position.data(), b.s.joint_position.data(),
                             sizeof(double) * a.s.joint_position.size()));
    ASSERT_EQ(0,
              std::memcmp(a.s.contact_wrench.data(), b.s.contact_wrench.data(), sizeof(a.s.contact_wrench)));
  }
}

TEST(SimWorldOverrides, OutOfRangeValuesAndAFrictionWithoutGroundAreRefusedNamingTheField) {
  auto refused = [](const std::string& scenario, const WorldOverrides& o) -> std::string {
    try {
      makeBulletWorldPlant(shippedScenario(scenario), shippedPhysics(), o);
    } catch (const WorldConfigError& e) {
      return e.what();
    }
    return "<accepted>";
  };
  WorldOverrides o;
  o.mass_scale = 1.5;
  EXPECT_NE(refused("stand", o).find("overrides.mass_scale: must be in [0.8, 1.2] (got 1.5)"),
            std::string::npos)
      << refused("stand", o);
  o = {};
  o.com_offset = Eigen::Vector3d(0, 0, NAN);
  EXPECT_NE(refused("stand", o).find("overrides.com_offset"), std::string::npos);
  o = {};
  o.start_com_dx = 0.2;
  EXPECT_NE(refused("stand", o).find("overrides.start_com_dx"), std::string::npos);
  o = {};
  o.ground_friction = 0.05;
  EXPECT_NE(refused("stand", o).find("overrides.ground_friction"), std::string::npos);
  o.ground_friction = 0.5;
  EXPECT_NE(refused("free_floating", o).find("overrides.ground_friction: the scenario has no ground"),
            std::string::npos);
  o = {};
  o.sensor_noise_scale = -1.0;
  EXPECT_NE(refused("stand", o).find("overrides.sensor_noise_scale"), std::string::npos);
}

// The wall's start 6 cm further back meets its targets only with a lopsided posture (the IK broke the
// mirror symmetry on a joint limit): refused, naming the problem, instead of a run from a posture nobody
// asked for.
TEST(SimWorldOverrides, AStartPostureThatLosesTheMirrorSymmetryIsRefused) {
  WorldOverrides o;
  o.start_com_dx = -0.06;
  try {
    makeBulletWorldPlant(shippedScenario("wall"), shippedPhysics(), o);
    FAIL() << "a lopsided start posture must be refused";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    for (const char* part : {"wall.yaml", "start_com_dx -0.06", "mirror-symmetric", "not reachable"})
      EXPECT_NE(what.find(part), std::string::npos) << part << " in: " << what;
  }
}

}  // namespace
}  // namespace toro::sim
