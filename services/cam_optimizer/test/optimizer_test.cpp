// Tests of the CAM motion optimizer (paper §II-C, eq. (8)-(10), eq. (19)) on the real URDF, in a standing
// double-support posture and in the wall-lean posture with both hands in contact:
//   (a) the QP meets eq. (9), checked against an independent computation of the CAM
//   (b) Ā of eq. (8) through the pseudo-inverse is consistent with A and J
//   (c) infeasibility is reported and the command falls back to the references
//   (d) the jump of ω_b^opt at the all-contacts -> double-support hand-over is below the stated bound
//   (e) NaN inputs -> fallback / failure, never a NaN command
//   (f) configuration errors name file, key and line
//   (g) step() does not allocate (this executable interposes malloc & co.)
#include <gtest/gtest.h>

#include "toro/testing/alloc_counter.hpp"
#include "toro/testing/errors.hpp"
#include "toro/testing/files.hpp"
#include "toro/testing/robot_postures.hpp"

#include <Eigen/LU>
#include <Eigen/QR>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "toro/cam_optimizer/optimizer.hpp"

// ---- allocation counting (g): forwards to glibc, counts while g_counting is set ----
using toro::testing::g_allocations;
using toro::testing::g_counting;

namespace toro::cam {
namespace {

using Contacts = std::array<bool, kNumContacts>;
constexpr Contacts kAll = {true, true, true, true};
constexpr Contacts kFeet = {true, true, false, false};
constexpr double kDt = 0.001;

const model::Model& robot() {
  return toro::testing::toroModel();
}
const Eigen::VectorXd& standingQ() {
  return toro::testing::solvedPosture("standing");
}
const Eigen::VectorXd& wallQ() {
  return toro::testing::solvedPosture("wall");
}

OptimizerConfig shippedConfig() {
  return core::loadConfig<OptimizerConfig>(std::string(TORO_CAM_CONFIG_DIR) + "/optimizer.yaml");
}
// The shipped configuration with eq. (9) a hard equality in double support too (the paper's QP).
OptimizerConfig equalityConfig() {
  OptimizerConfig c = shippedConfig();
  c.cam_weight_double_support = 0.0;
  return c;
}
// The wall stand-up's configuration: eq. (9) weighted in double support.
OptimizerConfig wallConfig() {
  return core::loadConfig<OptimizerConfig>(std::string(TORO_CAM_CONFIG_DIR) + "/wall.yaml");
}

int joint(const char* name) {
  return robot().jointId(name);
}

// exp([phi]x) as a quaternion (test-side, through Eigen's AngleAxis).
Eigen::Quaterniond expq(const Eigen::Vector3d& phi) {
  if (phi.norm() == 0.0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(phi.norm(), phi.normalized()));
}

// The planner's references at rest in posture q, with a CoM velocity and free-joint velocity references
// so that Ā_u ẋ_u^ref is not zero.
MotionInput makeInput(const Eigen::VectorXd& q, const Contacts& contacts, Phase phase = Phase::kPush) {
  const model::Model& m = robot();
  model::Data d(m);
  model::forwardKinematics(m, d, q);
  MotionInput in;
  in.time = 0.0;
  in.phase = phase;
  in.active_contacts = contacts;
  in.com_position_ref = model::centerOfMass(m, d);
  in.com_velocity_ref = Eigen::Vector3d(0.15, 0.0, 0.08);
  in.com_acceleration_ref = Eigen::Vector3d(1.0, 0.0, 0.5);
  in.com_impedance_mask = {true, false, true};
  in.waist_orientation_ref = Eigen::Quaterniond(q[6], q[3], q[4], q[5]);
  in.waist_angular_velocity_ref = Eigen::Vector3d(0.0, -0.2, 0.0);
  in.cam_ref.setZero();
  in.joint_position_ref = q.tail(m.njoints);
  in.joint_velocity_ref.setZero();
  in.joint_velocity_ref[joint("waist_yaw")] = 0.1;
  in.joint_velocity_ref[joint("neck_pitch")] = -0.3;
  in.estimate_valid = true;
  in.base_position = q.head<3>();
  in.base_orientation = in.waist_orientation_ref;
  in.joint_position = q.tail(m.njoints);
  return in;
}

bool commandFinite(const MotionOutput& o) {
  return o.com_position.allFinite() && o.com_velocity.allFinite() && o.com_acceleration.allFinite() &&
         o.waist_orientation.coeffs().allFinite() && std::abs(o.waist_orientation.norm() - 1.0) < 1e-9 &&
         o.waist_angular_velocity.allFinite() && o.joint_position.allFinite() &&
         o.joint_velocity.allFinite() && o.cam_ref.allFinite() && o.cam_achieved.allFinite();
}

// The command equals the references (fallback / pass-through semantics).
void expectReferences(const MotionInput& in, const MotionOutput& o) {
  EXPECT_EQ(o.com_position, in.com_position_ref);
  EXPECT_EQ(o.com_velocity, in.com_velocity_ref);
  EXPECT_EQ(o.com_acceleration, in.com_acceleration_ref);
  EXPECT_LT(o.waist_orientation.angularDistance(in.waist_orientation_ref), 1e-12);
  EXPECT_EQ(o.waist_angular_velocity, in.waist_angular_velocity_ref);
  EXPECT_EQ(o.joint_position, in.joint_position_ref);
  EXPECT_EQ(o.joint_velocity, in.joint_velocity_ref);
  EXPECT_EQ(o.active_contacts, in.active_contacts);
}

// ---------------- an independent reference for Ā (test-side construction) ----------------
// Chains by name (the library derives them from the tree): legs hip..ankle, arms shoulder..wrist.
std::vector<int> chainOf(std::size_t c) {
  static const std::array<std::pair<const char*, const char*>, 4> range = {
      {{"r_hip_roll", "r_ankle_pitch"},
       {"l_hip_roll", "l_ankle_pitch"},
       {"r_shoulder_pitch", "r_wrist_roll"},
       {"l_shoulder_pitch", "l_wrist_roll"}}};
  std::vector<int> out;
  for (int j = joint(range[c].first); j <= joint(range[c].second); ++j) out.push_back(j);
  return out;
}

struct ReferenceMap {
  Eigen::MatrixXd J;     // m x nv
  Eigen::MatrixXd A;     // 3 x nv
  Eigen::MatrixXd Abar;  // 3 x m
  Eigen::MatrixXd T;     // nv x nv: (ν_c, q̇) = T v
  std::vector<int> free_row;
};

// T built from the CoM Jacobian (ẋ_c = Jcom v), T⁻¹ by a numeric inverse, J⁺ by a complete
// orthogonal decomposition: nothing shared with the library but the model's Jacobians.
ReferenceMap referenceMap(const Eigen::VectorXd& q, const Contacts& contacts) {
  const model::Model& m = robot();
  model::Data d(m);
  model::forwardKinematics(m, d, q);
  model::centerOfMassJacobian(m, d);
  model::computeCentroidalMap(m, d);
  ReferenceMap r;
  r.T = Eigen::MatrixXd::Identity(m.nv, m.nv);
  r.T.topRows(3) = d.Jcom;
  const Eigen::MatrixXd Tinv = r.T.inverse();
  r.A = d.Ag.bottomRows(3) * Tinv;
  std::vector<Eigen::MatrixXd> rows;
  rows.push_back(Eigen::MatrixXd::Identity(6, m.nv));
  std::vector<bool> on_chain(static_cast<std::size_t>(m.njoints), false);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    if (!contacts[c]) continue;
    Eigen::MatrixXd Jf(6, m.nv);
    model::frameJacobian(m, d, m.frameId(kContactFrames[c]), Jf);
    rows.push_back((Jf * Tinv).topRows(kContactDims[c]));
    for (int j : chainOf(c)) on_chain[static_cast<std::size_t>(j)] = true;
  }
  int nrows = 0;
  for (const auto& b : rows) nrows += static_cast<int>(b.rows());
  r.free_row.assign(static_cast<std::size_t>(m.njoints), -1);
  int nfree = 0;
  for (int j = 0; j < m.njoints; ++j) {
    if (!on_chain[static_cast<std::size_t>(j)]) r.free_row[static_cast<std::size_t>(j)] = nrows + nfree++;
  }
  r.J = Eigen::MatrixXd::Zero(nrows + nfree, m.nv);
  int at = 0;
  for (const auto& b : rows) {
    r.J.middleRows(at, b.rows()) = b;
    at += static_cast<int>(b.rows());
  }
  for (int j = 0; j < m.njoints; ++j) {
    if (r.free_row[static_cast<std::size_t>(j)] >= 0)
      r.J(r.free_row[static_cast<std::size_t>(j)], 6 + j) = 1.0;
  }
  r.Abar = r.A * r.J.completeOrthogonalDecomposition().pseudoInverse();
  return r;
}

// ẋ of a command: (CoM velocity ref, ω_b cmd, contacts 0, free joints: joint_velocity_cmd).
Eigen::VectorXd taskVelocity(const ReferenceMap& r, const MotionInput& in, const MotionOutput& o) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(r.J.rows());
  x.head<3>() = in.com_velocity_ref;
  x.segment<3>(3) = o.waist_angular_velocity;
  for (std::size_t j = 0; j < r.free_row.size(); ++j) {
    if (r.free_row[j] >= 0) x[r.free_row[j]] = o.joint_velocity[static_cast<Eigen::Index>(j)];
  }
  return x;
}

// The model-coordinate velocity v of a double-support command: ω_b and every non-leg joint rate given,
// base linear velocity and leg rates solved so that both soles are still and the CoM moves at com_vel.
// Returns the CAM Ag_ang v computed with the model's own centroidal map (independent of T, J, Ā).
Eigen::Vector3d camOfDoubleSupportCommand(const Eigen::VectorXd& q, const Eigen::Vector3d& com_vel,
                                          const Eigen::Vector3d& omega, const JointVector& qd) {
  const model::Model& m = robot();
  model::Data d(m);
  model::forwardKinematics(m, d, q);
  model::centerOfMassJacobian(m, d);
  model::computeCentroidalMap(m, d);
  Eigen::MatrixXd M(15, m.nv), Jf(6, m.nv);
  model::frameJacobian(m, d, m.frameId("r_sole"), Jf);
  M.topRows(6) = Jf;
  model::frameJacobian(m, d, m.frameId("l_sole"), Jf);
  M.middleRows(6, 6) = Jf;
  M.bottomRows(3) = d.Jcom;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv);
  v.segment<3>(3) = omega;
  std::vector<int> unknown = {0, 1, 2};
  std::vector<bool> leg(static_cast<std::size_t>(m.njoints), false);
  for (std::size_t c : {0u, 1u}) {
    for (int j : chainOf(c)) {
      leg[static_cast<std::size_t>(j)] = true;
      unknown.push_back(6 + j);
    }
  }
  for (int j = 0; j < m.njoints; ++j) {
    if (!leg[static_cast<std::size_t>(j)]) v[6 + j] = qd[j];
  }
  Eigen::VectorXd target = Eigen::VectorXd::Zero(15);
  target.tail<3>() = com_vel;
  Eigen::MatrixXd Mu(15, static_cast<Eigen::Index>(unknown.size()));
  for (std::size_t i = 0; i < unknown.size(); ++i) Mu.col(static_cast<Eigen::Index>(i)) = M.col(unknown[i]);
  const Eigen::VectorXd xu = Mu.fullPivLu().solve(target - M * v);
  for (std::size_t i = 0; i < unknown.size(); ++i) v[unknown[i]] = xu[static_cast<Eigen::Index>(i)];
  EXPECT_LT((M * v - target).norm(), 1e-9);
  return d.Ag.bottomRows<3>() * v;
}

// ======================================= (b) Ā =======================================

TEST(CamTaskMap, LayoutOfTheTaskSpace) {
  CentroidalTaskMap map(robot(), 1e-12);
  ASSERT_TRUE(map.compute(standingQ(), kFeet));
  EXPECT_EQ(map.taskDim(), robot().nv);  // square: 6 + 12 + 15 free joints
  EXPECT_EQ(map.contactRow(0), 6);
  EXPECT_EQ(map.contactRow(1), 12);
  EXPECT_EQ(map.contactRow(2), -1);
  EXPECT_EQ(map.freeJointRow(joint("r_knee")), -1);
  EXPECT_GE(map.freeJointRow(joint("r_elbow")), 18);
  ASSERT_TRUE(map.compute(wallQ(), kAll));
  EXPECT_EQ(map.taskDim(), 6 + 12 + 6 + 3);  // wide: hands are 3-D point contacts
  EXPECT_EQ(map.contactRow(2), 18);
  EXPECT_EQ(map.contactRow(3), 21);
  EXPECT_EQ(map.freeJointRow(joint("r_elbow")), -1);
  EXPECT_EQ(map.freeJointRow(joint("waist_yaw")), 24);
  EXPECT_EQ(map.freeJointRow(joint("neck_pitch")), 26);
  EXPECT_EQ(map.chain(2), chainOf(2));
  // A's CoM-velocity columns vanish (CAM about the CoM).
  EXPECT_LT(map.momentumMatrix().leftCols<3>().norm(), 1e-9);
}

TEST(CamTaskMap, AbarEqualsAnIndependentPseudoInverse) {
  CentroidalTaskMap map(robot(), 1e-12);
  for (const auto& [q, contacts] : {std::pair{standingQ(), kFeet}, std::pair{wallQ(), kAll},
                                    std::pair{wallQ(), Contacts{true, true, true, false}}}) {
    ASSERT_TRUE(map.compute(q, contacts));
    const ReferenceMap ref = referenceMap(q, contacts);
    const int m = map.taskDim();
    ASSERT_EQ(m, ref.J.rows());
    EXPECT_LT((map.jacobian().topRows(m) - ref.J).norm(), 1e-9 * ref.J.norm());
    EXPECT_LT((map.momentumMatrix() - ref.A).norm(), 1e-9 * ref.A.norm());
    const Eigen::MatrixXd abar = map.abarTransposed().topRows(m).transpose();
    EXPECT_LT((abar - ref.Abar).norm(), 1e-6 * ref.Abar.norm()) << "contacts " << contacts[2] << contacts[3];
    EXPECT_EQ(map.abarTransposed().bottomRows(robot().nv - m).norm(), 0.0);
  }
}

TEST(CamTaskMap, AbarGivesTheCamOfContactConsistentMotions) {
  const model::Model& m = robot();
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  CentroidalTaskMap map(m, 1e-12);
  for (const auto& [q, contacts] : {std::pair{standingQ(), kFeet}, std::pair{wallQ(), kAll}}) {
    ASSERT_TRUE(map.compute(q, contacts));
    const ReferenceMap ref = referenceMap(q, contacts);
    const int rows = ref.J.rows();
    // Contact rows of J (in (ν_c, q̇) coordinates) and their null space.
    std::vector<int> crow;
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      for (int k = 0; contacts[c] && k < kContactDims[c]; ++k)
        crow.push_back(map.contactRow(static_cast<int>(c)) + k);
    }
    Eigen::MatrixXd Jc(static_cast<Eigen::Index>(crow.size()), m.nv);
    for (std::size_t i = 0; i < crow.size(); ++i) Jc.row(static_cast<Eigen::Index>(i)) = ref.J.row(crow[i]);
    const Eigen::MatrixXd pinvJ = ref.J.completeOrthogonalDecomposition().pseudoInverse();
    for (int trial = 0; trial < 5; ++trial) {
      // A random (ν_c, q̇) with all contacts still: project a random vector on null(Jc).
      Eigen::VectorXd y(m.nv);
      for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = n01(rng);
      y -= Jc.completeOrthogonalDecomposition().solve(Jc * y);
      ASSERT_LT((Jc * y).norm(), 1e-9);
      // Hand point contacts: J is wide; Ā J y is the CAM of the minimum-norm motion with the same ẋ
      // (the arms' self-motion, null(J), is not in ẋ). Compare on that part of y.
      const Eigen::VectorXd y_row = pinvJ * (ref.J * y);
      const Eigen::VectorXd xdot = map.jacobian().topRows(rows) * y;
      const Eigen::Vector3d via_abar = map.abarTransposed().topRows(rows).transpose() * xdot;
      const Eigen::Vector3d direct = map.momentumMatrix() * y_row;
      EXPECT_LT((via_abar - direct).norm(), 1e-6 * std::max(1.0, direct.norm()));
      if (rows == m.nv) {
        // Square J: every contact-consistent motion, and the CAM straight from the model's Ag v.
        EXPECT_LT((y_row - y).norm(), 1e-8 * y.norm());
        const Eigen::VectorXd v = ref.T.inverse() * y;
        const Eigen::Vector3d cam_model = map.data().Ag.bottomRows<3>() * v;
        EXPECT_LT((via_abar - cam_model).norm(), 1e-6 * std::max(1.0, cam_model.norm()));
      }
    }
  }
}

// ======================================= (a) eq. (9) =======================================

TEST(CamOptimizer, MeetsTheCamConstraintInDoubleSupportAndWithHandsInContact) {
  const std::vector<Eigen::Vector3d> l_refs = {
      {0.0, 0.0, 0.0}, {0.0, 0.5, 0.0}, {0.0, -1.0, 0.0}, {0.2, -0.4, 0.1}, {-0.3, 0.8, -0.2}};
  for (const auto& [q, contacts] : {std::pair{standingQ(), kFeet}, std::pair{wallQ(), kAll}}) {
    MotionOptimizer opt(robot(), equalityConfig());
    MotionInput in = makeInput(q, contacts);
    MotionOutput out;
    const ReferenceMap ref = referenceMap(q, contacts);
    int tick = 0;
    for (const Eigen::Vector3d& l : l_refs) {
      for (int k = 0; k < 5; ++k, ++tick) {
        in.time = tick * kDt;
        in.cam_ref = l;
        opt.step(in, out);
        ASSERT_EQ(out.status, MotionStatus::kOptimal)
            << toString(out.note) << " " << qp::toString(out.qp_status);
        EXPECT_EQ(out.qp_variables, contacts[2] ? 3 : 15);
        EXPECT_LT((out.cam_achieved - l).norm(), 1e-6);
        EXPECT_LT(out.cam_residual, 1e-6);
        // Independently: the CAM of the command through the test's own Ā = A J⁺ ...
        const Eigen::Vector3d cam_ref_map = ref.Abar * taskVelocity(ref, in, out);
        EXPECT_LT((cam_ref_map - l).norm(), 1e-6) << "l_ref " << l.transpose();
        // ... and in double support straight from the model's Ag v of the equivalent joint motion.
        if (!contacts[2]) {
          const Eigen::Vector3d cam_model = camOfDoubleSupportCommand(
              q, in.com_velocity_ref, out.waist_angular_velocity, out.joint_velocity);
          EXPECT_LT((cam_model - l).norm(), 1e-6) << "l_ref " << l.transpose();
        }
        EXPECT_TRUE(commandFinite(out));
        // Only the adjusted DoFs change.
        EXPECT_EQ(out.com_position, in.com_position_ref);
        EXPECT_EQ(out.joint_velocity[joint("neck_pitch")], in.joint_velocity_ref[joint("neck_pitch")]);
        EXPECT_EQ(out.joint_position[joint("r_knee")], in.joint_position_ref[joint("r_knee")]);
      }
    }
  }
}

TEST(CamOptimizer, PushPhaseWithAllContactsIsDeterminedByTheConstraint) {
  // 3 variables, 3 equalities eq. (19): ω_b^opt does not depend on the cost (K_p, weights).
  OptimizerConfig a = shippedConfig(), b = shippedConfig();
  b.kp_waist = 50.0;
  b.weight_waist = 7.0;
  b.weight_rate = 0.0;
  MotionOptimizer oa(robot(), a), ob(robot(), b);
  MotionInput in = makeInput(wallQ(), kAll);
  in.waist_orientation_ref =
      in.waist_orientation_ref * Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  MotionOutput xa, xb;
  for (int k = 0; k < 10; ++k) {
    in.time = k * kDt;
    oa.step(in, xa);
    ob.step(in, xb);
    ASSERT_EQ(xa.status, MotionStatus::kOptimal);
    ASSERT_EQ(xb.status, MotionStatus::kOptimal);
    EXPECT_LT((xa.waist_angular_velocity - xb.waist_angular_velocity).norm(), 1e-9);
    EXPECT_GT(xa.waist_angular_velocity.norm(), 1e-3);  // the unchanged DoFs' CAM is compensated
  }
}

// ======================================= (c) infeasible =======================================

// Steps `opt` on `in` at the ticks [from, to) (in.time = tick kDt) up to the first step that is not
// optimal (a test failure); true when all were optimal.
bool stepsAllOptimal(MotionOptimizer& opt, MotionInput& in, MotionOutput& out, int from, int to) {
  for (int k = from; k < to; ++k) {
    in.time = k * kDt;
    opt.step(in, out);
    if (out.status != MotionStatus::kOptimal) {
      ADD_FAILURE() << "tick " << k << ": " << toString(out.note) << " " << qp::toString(out.qp_status);
      return false;
    }
  }
  return true;
}

TEST(CamOptimizer, InfeasibleConstraintFallsBackToTheReferences) {
  OptimizerConfig cfg = shippedConfig();
  cfg.waist_angular_velocity_limit = 1e-4;
  MotionOptimizer opt(robot(), cfg);
  MotionInput rest = makeInput(wallQ(), kAll);  // at rest: zero CAM is feasible with ω_b ≈ 0
  rest.com_velocity_ref.setZero();
  rest.joint_velocity_ref.setZero();
  MotionOutput out;
  ASSERT_TRUE(stepsAllOptimal(opt, rest, out, 0, 5));
  int tick = 5;
  EXPECT_EQ(out.dt, kDt);
  MotionInput in = makeInput(wallQ(), kAll);
  in.cam_ref = Eigen::Vector3d(0.0, 5.0, 0.0);
  for (int k = 0; k < 3; ++k, ++tick) {
    in.time = tick * kDt;
    opt.step(in, out);
    EXPECT_EQ(out.status, MotionStatus::kFallback);
    EXPECT_EQ(out.note, MotionNote::kQpFailed);
    EXPECT_EQ(out.qp_status, qp::QpStatus::kInfeasible);
    EXPECT_EQ(out.qp_variables, 3);
    expectReferences(in, out);
    EXPECT_TRUE(commandFinite(out));
    EXPECT_EQ(out.fallback_consecutive, static_cast<std::uint64_t>(k + 1));
    EXPECT_EQ(out.fallback_total, static_cast<std::uint64_t>(k + 1));
    EXPECT_GT((out.cam_achieved - in.cam_ref).norm(), 1.0);  // the CAM the references imply
  }
  // Feasible again: optimal, restarted from the references (no integration step from before).
  rest.time = tick * kDt;
  opt.step(rest, out);
  EXPECT_EQ(out.status, MotionStatus::kOptimal);
  EXPECT_EQ(out.fallback_consecutive, 0u);
  EXPECT_EQ(out.fallback_total, 3u);
  EXPECT_EQ(out.dt, 0.0);
  EXPECT_LT(out.waist_orientation.angularDistance(rest.waist_orientation_ref), 1e-12);
  EXPECT_LT(out.waist_angular_velocity.norm(), 1e-4 + 1e-9);
}

TEST(CamOptimizer, TinyArmBoundsMakeDoubleSupportInfeasible) {
  OptimizerConfig cfg = equalityConfig();
  cfg.waist_angular_velocity_limit = 1e-4;
  cfg.arm_velocity_fraction = 1e-4;
  MotionOptimizer opt(robot(), cfg);
  MotionInput in = makeInput(standingQ(), kFeet);
  in.cam_ref = Eigen::Vector3d(0.0, -3.0, 0.0);
  MotionOutput out;
  opt.step(in, out);
  EXPECT_EQ(out.status, MotionStatus::kFallback);
  EXPECT_EQ(out.qp_variables, 15);
  expectReferences(in, out);
}

// ======================================= (d) the hand-over =======================================

struct HandOver {
  MotionOutput last_contacts, first_double;
  std::vector<MotionOutput> after;
  MotionInput in_double;
};

// 40 push ticks with all contacts, then the hands leave the active set. com_velocity: the CoM velocity
// reference (its CAM through J⁺ moves the arms while the hands are held; at the release their CAM
// changes, which eq. (9) makes ω_b compensate: the r-term of the bound).
HandOver runHandOver(const OptimizerConfig& cfg, const Eigen::Vector3d& com_velocity) {
  MotionOptimizer opt(robot(), cfg);
  MotionInput in = makeInput(wallQ(), kAll);
  in.com_velocity_ref = com_velocity;
  if (com_velocity.norm() == 0.0) in.joint_velocity_ref.setZero();
  in.waist_angular_velocity_ref = Eigen::Vector3d(0.0, -0.8, 0.0);  // the planner's "upright" motion
  HandOver h;
  MotionOutput out;
  EXPECT_TRUE(stepsAllOptimal(opt, in, out, 0, 40));
  int k = 40;
  h.last_contacts = out;
  in.active_contacts = kFeet;
  in.phase = Phase::kRise;
  in.time = k++ * kDt;
  opt.step(in, h.first_double);
  h.in_double = in;
  for (int i = 0; i < 20; ++i, ++k) {
    in.time = k * kDt;
    opt.step(in, out);
    h.after.push_back(out);
  }
  return h;
}

// eq. (9) of a double-support tick from the test's own Ā (wall-lean posture, feet only): Ā_a (3 x 15: ω_b,
// then the 12 arm joints) and b = l_c^ref − Ā_u ẋ_u^ref.
struct Eq9 {
  Eigen::MatrixXd Aa;
  Eigen::Vector3d b;
};
Eq9 doubleSupportEq9(const MotionInput& in) {
  const ReferenceMap ref = referenceMap(wallQ(), kFeet);
  Eq9 e;
  e.Aa.resize(3, 15);
  e.Aa.leftCols<3>() = ref.Abar.middleCols<3>(3);
  for (int i = 0; i < 12; ++i)
    e.Aa.col(3 + i) = ref.Abar.col(
        ref.free_row[static_cast<std::size_t>(joint(kArmJointNames[static_cast<std::size_t>(i)]))]);
  Eigen::VectorXd xu = Eigen::VectorXd::Zero(ref.J.rows());
  xu.head<3>() = in.com_velocity_ref;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (ref.free_row[j] >= 0) xu[ref.free_row[j]] = in.joint_velocity_ref[static_cast<Eigen::Index>(j)];
  }
  for (const char* n : kArmJointNames) xu[ref.free_row[static_cast<std::size_t>(joint(n))]] = 0.0;
  e.b = in.cam_ref - ref.Abar * xu;
  return e;
}

TEST(CamOptimizer, HandOverJumpStaysBelowTheStatedBound) {
  const OptimizerConfig cfg = equalityConfig();
  const HandOver h = runHandOver(cfg, Eigen::Vector3d(0.3, 0.0, 0.1));
  const MotionOutput& a = h.last_contacts;
  const MotionOutput& b = h.first_double;
  ASSERT_EQ(a.qp_variables, 3);
  ASSERT_EQ(b.status, MotionStatus::kOptimal) << toString(b.note);
  ASSERT_EQ(b.qp_variables, 15);
  // Initialised from the last solution of the all-contacts QP (§IV-A) ...
  EXPECT_EQ(b.xa_prev.head<3>(), a.waist_angular_velocity);
  EXPECT_EQ(b.xa_prev.tail<12>().norm(), 0.0);  // arm velocity references
  // ... and the integrated states continue: R_opt one exponential step further, arms at their refs.
  const Eigen::Quaterniond expected = expq(kDt * a.waist_angular_velocity) * a.waist_orientation;
  EXPECT_LT(b.waist_orientation.angularDistance(expected), 1e-12);
  for (const char* n : kArmJointNames)
    EXPECT_EQ(b.joint_position[joint(n)], h.in_double.joint_position_ref[joint(n)]);

  const double jump = (b.waist_angular_velocity - a.waist_angular_velocity).norm();
  ASSERT_TRUE(std::isfinite(b.rate_change_bound));
  EXPECT_LE(jump, b.rate_change + 1e-12);
  EXPECT_LE(b.rate_change, b.rate_change_bound);

  // The bound recomputed here from its formula with the test's own Ā.
  const Eq9 eq9 = doubleSupportEq9(h.in_double);
  const Eigen::MatrixXd& Aa = eq9.Aa;
  const Eigen::VectorXd p = b.xa_prev, e = b.xa_desired - b.xa_prev;
  const Eigen::Vector3d r = eq9.b - Aa * p;
  const double w = cfg.weight_waist, wa = cfg.weight_arms, wr = cfg.weight_rate;
  double pull = 0.0;
  for (int i = 0; i < 15; ++i) {
    const double wi = i < 3 ? w : wa;
    pull += wi * wi * e[i] * e[i] / (wi + wr);
  }
  const double hmin = std::min(w, wa) + wr, hmax = std::max(w, wa) + wr;
  const double sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(Aa).singularValues().minCoeff();
  const double bound = std::sqrt(pull / hmin + r.squaredNorm() * hmax / (hmin * sigma * sigma));
  EXPECT_NEAR(b.rate_change_bound, bound, 1e-6 * bound);
  // And ẋ_a^opt is the minimiser of the stated QP: eq. (9) holds and, no bound being active, the cost
  // gradient W (x − d) + w_rate (x − p) lies in the row space of Ā_a (KKT).
  const Eigen::VectorXd x = b.xa_opt;
  Eigen::VectorXd grad(15);
  for (int i = 0; i < 15; ++i) grad[i] = (i < 3 ? w : wa) * (x[i] - b.xa_desired[i]) + wr * (x[i] - p[i]);
  const Eigen::VectorXd lambda = Aa.transpose().colPivHouseholderQr().solve(grad);
  EXPECT_LT((Aa.transpose() * lambda - grad).norm(), 1e-8 * std::max(1.0, grad.norm()));
  EXPECT_LT((Aa * x - eq9.b).norm(), 1e-6);
  // The following double-support ticks obey their bounds too.
  for (const MotionOutput& o : h.after) {
    ASSERT_EQ(o.status, MotionStatus::kOptimal);
    EXPECT_LE(o.rate_change, o.rate_change_bound);
  }
  std::cout << "hand-over: |d omega| = " << jump << " rad/s, bound " << b.rate_change_bound << "\n";
}

TEST(CamOptimizer, RateTermIsWhatKeepsTheHandOverJumpSmall) {
  // At rest (r = 0 at the release): the jump is the posture pull of eq. (10) toward ω_b^ref, which the
  // rate term shrinks by w/(w + w_rate).
  OptimizerConfig with = equalityConfig(), without = equalityConfig();
  without.weight_rate = 0.0;
  const HandOver hw = runHandOver(with, Eigen::Vector3d::Zero()),
                 h0 = runHandOver(without, Eigen::Vector3d::Zero());
  ASSERT_EQ(hw.first_double.status, MotionStatus::kOptimal);
  ASSERT_EQ(h0.first_double.status, MotionStatus::kOptimal);
  const double jump_with =
      (hw.first_double.waist_angular_velocity - hw.last_contacts.waist_angular_velocity).norm();
  const double jump_without =
      (h0.first_double.waist_angular_velocity - h0.last_contacts.waist_angular_velocity).norm();
  std::cout << "hand-over jump with w_rate " << with.weight_rate << ": " << jump_with
            << ", without: " << jump_without << " (bound with: " << hw.first_double.rate_change_bound
            << ")\n";
  EXPECT_GT(jump_without, 0.01);
  // Unconstrained, the pull would shrink by w/(w + w_rate) = 1/11; eq. (9) keeps the ratio near it.
  EXPECT_LT(jump_with, 0.2 * jump_without);
  EXPECT_LE(hw.first_double.rate_change, hw.first_double.rate_change_bound);
  EXPECT_LE(h0.first_double.rate_change, h0.first_double.rate_change_bound);
}

// ================================ eq. (9) weighted in double support ================================

// Double support at rest (standing posture, every velocity reference 0, l_c^ref = 0): one step at t = 0
// starts R_opt at the waist reference, which is then turned by `turn` (world axes); the input to go on with.
MotionInput startWaistTurn(MotionOptimizer& opt, const Eigen::AngleAxisd& turn, MotionOutput& out) {
  MotionInput in = makeInput(standingQ(), kFeet, Phase::kRise);
  in.com_velocity_ref.setZero();
  in.joint_velocity_ref.setZero();
  in.waist_angular_velocity_ref.setZero();
  in.time = 0.0;
  opt.step(in, out);
  EXPECT_EQ(out.status, MotionStatus::kOptimal);
  in.waist_orientation_ref = Eigen::Quaterniond(turn) * out.waist_orientation;
  return in;
}

TEST(CamOptimizer, WeightedEq9IsTheMinimiserOfItsCostAndObeysItsBound) {
  // The wall's double-support instance (w_l > 0): at the hand-over ẋ_a^opt minimises
  // ½ Σ w_i (x − d)² + ½ w_rate ‖x − p‖² + ½ w_l ‖Ā_a x − b‖² (gradient 0, no bound active), with Ā_a
  // and b from the test's own Ā; the jump obeys B_w = ‖W e + w_l Ā_aᵀ r‖ / h_min.
  const OptimizerConfig cfg = wallConfig();
  ASSERT_GT(cfg.cam_weight_double_support, 0.0);
  const HandOver h = runHandOver(cfg, Eigen::Vector3d(0.3, 0.0, 0.1));
  const MotionOutput& o = h.first_double;
  ASSERT_EQ(o.status, MotionStatus::kOptimal) << toString(o.note);
  ASSERT_EQ(o.qp_variables, 15);
  const Eq9 eq9 = doubleSupportEq9(h.in_double);
  const double w = cfg.weight_waist, wa = cfg.weight_arms, wr = cfg.weight_rate,
               wl = cfg.cam_weight_double_support;
  const Eigen::VectorXd x = o.xa_opt, p = o.xa_prev, d = o.xa_desired;
  Eigen::VectorXd grad = wl * eq9.Aa.transpose() * (eq9.Aa * x - eq9.b);
  Eigen::VectorXd we(15);
  for (int i = 0; i < 15; ++i) {
    const double wi = i < 3 ? w : wa;
    grad[i] += wi * (x[i] - d[i]) + wr * (x[i] - p[i]);
    we[i] = wi * (d[i] - p[i]);
  }
  EXPECT_LT(grad.norm(), 1e-6 * std::max(1.0, we.norm()));  // the two Ā agree to ~1e-8 relative
  EXPECT_LT((o.cam_achieved - (eq9.Aa * x - eq9.b + h.in_double.cam_ref)).norm(), 1e-6);
  const double bound = (we + wl * eq9.Aa.transpose() * (eq9.b - eq9.Aa * p)).norm() / (std::min(w, wa) + wr);
  EXPECT_NEAR(o.rate_change_bound, bound, 1e-6 * bound);
  EXPECT_LE(o.rate_change, o.rate_change_bound);
  for (const MotionOutput& a : h.after) {
    ASSERT_EQ(a.status, MotionStatus::kOptimal);
    EXPECT_LE(a.rate_change, a.rate_change_bound);
  }
  // The contacts instance before the release kept eq. (9) an equality (eq. (19)).
  EXPECT_LT(h.last_contacts.cam_residual, 1e-6);
}

TEST(CamOptimizer, WeightedEq9LetsTheWaistComeUprightAtTheCostOfCam) {
  // A pitched waist (0.5 rad) to bring upright in double support, everything else at rest, l_c^ref = 0:
  // as an equality the waist can only turn as far as the arms' counter-rotation allows; weighted it turns
  // faster and the QP gives up CAM for it; a very large w_l approaches the equality.
  auto run = [](double wl) {
    OptimizerConfig cfg = shippedConfig();
    cfg.cam_weight_double_support = wl;
    cfg.weight_rate = 0.0;
    MotionOptimizer opt(robot(), cfg);
    MotionOutput out;
    MotionInput in = startWaistTurn(opt, Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()), out);
    double max_residual = 0.0;
    for (int k = 1; k <= 200; ++k) {
      in.time = k * kDt;
      opt.step(in, out);
      EXPECT_EQ(out.status, MotionStatus::kOptimal);
      max_residual = std::max(max_residual, out.cam_residual);
    }
    return std::pair{out.waist_orientation.angularDistance(in.waist_orientation_ref), max_residual};
  };
  const auto [err_eq, res_eq] = run(0.0);
  const auto [err_w, res_w] = run(0.3);
  const auto [err_stiff, res_stiff] = run(1e4);
  std::cout << "waist error after 0.2 s: equality " << err_eq << " rad (CAM residual " << res_eq
            << "), w_l 0.3 " << err_w << " (" << res_w << "), w_l 1e4 " << err_stiff << " (" << res_stiff
            << ")\n";
  EXPECT_LT(res_eq, 1e-6);
  EXPECT_LT(err_w, 0.5 * err_eq);
  EXPECT_GT(res_w, 0.5);  // [kg m²/s]: the CAM the weighted QP gave up
  EXPECT_LT(res_stiff, 0.1 * res_w);
  EXPECT_LT(std::abs(err_stiff - err_eq), 0.1 * (err_eq - err_w));
}

// ======================================= integration, phases =======================================

TEST(CamOptimizer, IntegratesTheWaistAndTheArmsWithTheHeaderTime) {
  MotionOptimizer opt(robot(), shippedConfig());
  MotionInput in = makeInput(standingQ(), kFeet, Phase::kRise);
  // Arm references away from the start: the arms move (K_p), the waist compensates their CAM.
  const int elbow = joint("r_elbow");
  MotionOutput prev, out;
  const std::vector<double> times = {0.0, 0.001, 0.002, 0.0025, 1.0, 0.9, 0.901};
  const std::vector<double> dts = {0.0, 0.001, 0.001, 0.0005, 0.02, 1e-4, 0.001};
  for (std::size_t k = 0; k < times.size(); ++k) {
    in.time = times[k];
    in.joint_velocity_ref[elbow] = 0.5;
    opt.step(in, out);
    ASSERT_EQ(out.status, MotionStatus::kOptimal);
    EXPECT_NEAR(out.dt, dts[k], 1e-15) << k;
    if (k > 0) {
      const Eigen::Quaterniond R = expq(out.dt * prev.waist_angular_velocity) * prev.waist_orientation;
      EXPECT_LT(out.waist_orientation.angularDistance(R), 1e-12);
      for (const char* n : kArmJointNames) {
        EXPECT_NEAR(out.joint_position[joint(n)],
                    prev.joint_position[joint(n)] + out.dt * prev.joint_velocity[joint(n)], 1e-14);
      }
    } else {
      EXPECT_EQ(out.joint_position, in.joint_position_ref);
    }
    prev = out;
  }
  EXPECT_GT(std::abs(out.joint_velocity[elbow]), 0.1);
  EXPECT_NE(out.joint_position[elbow], in.joint_position_ref[elbow]);
}

TEST(CamOptimizer, TheWaistIsPulledTowardItsReference) {
  // eq. (10): with everything at rest and l_c^ref = 0, a waist reference away from the start makes
  // ω_b^opt point along the error (the QP projects ẋ_a^d onto eq. (9)) and the error shrink.
  OptimizerConfig cfg = equalityConfig();
  cfg.weight_rate = 0.0;
  MotionOptimizer opt(robot(), cfg);
  MotionOutput out;
  MotionInput in = startWaistTurn(opt, Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()), out);
  double first_error = 0.0;
  for (int k = 1; k <= 300; ++k) {
    in.time = k * kDt;
    opt.step(in, out);
    ASSERT_EQ(out.status, MotionStatus::kOptimal);
    const double err = out.waist_orientation.angularDistance(in.waist_orientation_ref);
    if (k == 1) {
      first_error = err;
      EXPECT_GT(out.waist_angular_velocity.z(), 1e-3);  // along the yaw error
    }
    EXPECT_LT(out.cam_residual, 1e-6);
  }
  EXPECT_LT(out.waist_orientation.angularDistance(in.waist_orientation_ref), 0.9 * first_error);
}

TEST(CamOptimizer, StandingHandsTheCommandBackToTheReferencesSmoothly) {
  // RISE drives the waist command away from its (upright) reference; STANDING brings it back along the
  // quintic scaling in standing_hand_back_time: no jump on the first STANDING tick, the reference at
  // the end, pass-through status throughout.
  const OptimizerConfig cfg = shippedConfig();
  MotionOptimizer opt(robot(), cfg);
  MotionInput in = makeInput(standingQ(), kFeet, Phase::kRise);
  in.waist_angular_velocity_ref.setZero();
  MotionOutput out;
  // The CoM moves: eq. (9) turns the waist away from its reference.
  ASSERT_TRUE(stepsAllOptimal(opt, in, out, 0, 200));
  const Eigen::Quaterniond last_opt = out.waist_orientation;
  const double away = last_opt.angularDistance(in.waist_orientation_ref);
  ASSERT_GT(away, 0.01) << "the test needs the command away from the reference";
  in.phase = Phase::kStanding;
  in.com_velocity_ref.setZero();
  const int n = static_cast<int>(std::lround(cfg.standing_hand_back_time / kDt));
  double max_step = 0.0;
  Eigen::Quaterniond prev = last_opt;
  for (int k = 200; k <= 200 + n + 10; ++k) {
    in.time = k * kDt;
    opt.step(in, out);
    ASSERT_EQ(out.status, MotionStatus::kPassThrough);
    EXPECT_EQ(out.note, MotionNote::kStandingHandBack);
    ASSERT_TRUE(commandFinite(out));
    max_step = std::max(max_step, out.waist_orientation.angularDistance(prev));
    prev = out.waist_orientation;
  }
  // A quintic's largest rate is 1.875 times its mean: per tick at most 1.875 * away / n (+ rounding).
  EXPECT_LT(max_step, 1.875 * away / n + 1e-6);
  EXPECT_LT(out.waist_orientation.angularDistance(in.waist_orientation_ref), 1e-9);
  EXPECT_NEAR(out.waist_angular_velocity.norm(), 0.0, 1e-9);
}

TEST(CamOptimizer, PassThroughPhasesAndDisabledResetTheState) {
  MotionOptimizer opt(robot(), shippedConfig());
  MotionInput in = makeInput(wallQ(), kAll);
  MotionOutput out;
  for (Phase ph : {Phase::kIdle, Phase::kHold, Phase::kAbort}) {
    in.phase = ph;
    opt.step(in, out);
    EXPECT_EQ(out.status, MotionStatus::kPassThrough);
    EXPECT_EQ(out.note, MotionNote::kPhase);
    expectReferences(in, out);
  }
  in.phase = Phase::kPush;
  for (int k = 0; k < 50; ++k) {
    in.time = 1.0 + k * kDt;
    opt.step(in, out);
    ASSERT_EQ(out.status, MotionStatus::kOptimal);
  }
  EXPECT_GT(out.waist_orientation.angularDistance(in.waist_orientation_ref), 1e-4);  // R_opt moved
  in.phase = Phase::kHold;
  opt.step(in, out);
  EXPECT_EQ(out.status, MotionStatus::kPassThrough);
  in.phase = Phase::kPush;
  opt.step(in, out);
  EXPECT_EQ(out.status, MotionStatus::kOptimal);
  EXPECT_EQ(out.dt, 0.0);
  EXPECT_LT(out.waist_orientation.angularDistance(in.waist_orientation_ref), 1e-12);  // restarted

  OptimizerConfig off = shippedConfig();
  off.enabled = false;
  MotionOptimizer disabled(robot(), off);
  disabled.step(in, out);
  EXPECT_EQ(out.status, MotionStatus::kPassThrough);
  EXPECT_EQ(out.note, MotionNote::kDisabled);
  expectReferences(in, out);
}

// ======================================= (e) NaN =======================================

TEST(CamOptimizer, NonFiniteInputsNeverGiveANonFiniteCommand) {
  MotionOptimizer opt(robot(), shippedConfig());
  const MotionInput good = makeInput(wallQ(), kAll);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MotionOutput out;
  MotionInput in = good;
  opt.step(in, out);
  ASSERT_EQ(out.status, MotionStatus::kOptimal);
  const JointVector held = out.joint_position;
  int tick = 1;
  auto step = [&](MotionInput x) {
    x.time = tick++ * kDt;
    opt.step(x, out);
    EXPECT_TRUE(commandFinite(out)) << toString(out.note);
    return x;
  };
  // Estimate or time or cam_ref broken: fall back to the (good) references.
  for (auto breakIt : std::vector<void (*)(MotionInput&, double)>{
           [](MotionInput&x, double v) { x.joint_position[3] = v; },
           [](MotionInput&x, double v) { x.base_position.y() = v; },
           [](MotionInput&x, double v) { x.base_orientation.w() = v; },
           [](MotionInput&x, double) { x.estimate_valid = false; },
           [](MotionInput&x, double) { x.num_joint_estimates = 12; },
       }) {
    MotionInput x = good;
    breakIt(x, nan);
    x = step(x);
    EXPECT_EQ(out.status, MotionStatus::kFallback);
    EXPECT_EQ(out.note, MotionNote::kInvalidEstimate);
    expectReferences(x, out);
  }
  MotionInput x = good;
  x.cam_ref.y() = nan;
  x = step(x);
  EXPECT_EQ(out.note, MotionNote::kInvalidCamReference);
  EXPECT_EQ(out.cam_ref, Eigen::Vector3d::Zero());
  x = good;
  x.time = nan;  // not through step(): it sets the time
  opt.step(x, out);
  EXPECT_EQ(out.status, MotionStatus::kFallback);
  EXPECT_EQ(out.note, MotionNote::kInvalidTime);
  EXPECT_TRUE(commandFinite(out));
  EXPECT_EQ(out.fallback_consecutive, 7u);

  // The references themselves broken: kFailed, bad entries held (positions) or zeroed (velocities).
  x = good;
  x.joint_position_ref[16] = nan;
  x.joint_velocity_ref[17] = std::numeric_limits<double>::infinity();
  x.com_velocity_ref.x() = nan;
  x = step(x);
  EXPECT_EQ(out.status, MotionStatus::kFailed);
  EXPECT_EQ(out.note, MotionNote::kInvalidReference);
  EXPECT_EQ(out.joint_position[16], held[16]);
  EXPECT_EQ(out.joint_position[15], good.joint_position_ref[15]);
  EXPECT_EQ(out.joint_velocity[17], 0.0);
  EXPECT_EQ(out.com_velocity.x(), 0.0);
  EXPECT_EQ(out.failed_total, 1u);
  x = good;
  x.waist_orientation_ref.coeffs() *= 2.0;  // not a unit quaternion
  x.num_joint_refs = 5;
  x = step(x);
  EXPECT_EQ(out.status, MotionStatus::kFailed);
  EXPECT_EQ(out.fallback_consecutive, 9u);

  // Outside the optimised phases a kFailed tick is no fallback of the optimiser (IDLE without joints).
  x = good;
  x.phase = Phase::kIdle;
  x.num_joint_refs = 0;
  x = step(x);
  EXPECT_EQ(out.status, MotionStatus::kFailed);
  EXPECT_EQ(out.fallback_consecutive, 0u);
  EXPECT_EQ(out.fallback_total, 9u);
  EXPECT_EQ(out.failed_total, 3u);
  EXPECT_EQ(out.joint_position, held);  // the last command (the references of the wall posture)

  // Good again: optimal, counters continue.
  x = step(good);
  EXPECT_EQ(out.status, MotionStatus::kOptimal);
  EXPECT_EQ(out.fallback_consecutive, 0u);
  EXPECT_EQ(out.fallback_total, 9u);
  EXPECT_EQ(out.failed_total, 3u);
}

// ======================================= (f) configuration =======================================

using toro::testing::lineOf;
using toro::testing::replacedOnce;

std::string errorOf(const std::string& text) {
  return toro::testing::errorMessageOf<ConfigError>(
      [&] { core::parseConfig<OptimizerConfig>(text, "bad.yaml"); });
}

TEST(CamConfig, ShippedFileLoads) {
  const OptimizerConfig c = shippedConfig();
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(c.kp_waist, 10.0);
  EXPECT_EQ(c.kp_arms, 1.0);
  EXPECT_EQ(c.weight_waist, 10.0);
  EXPECT_EQ(c.weight_arms, 1.0);
  EXPECT_EQ(c.weight_rate, 10.0);
  EXPECT_EQ(c.cam_weight_double_support, 0.0);
  const OptimizerConfig wall = wallConfig();  // optimizer.yaml but eq. (9) weighted in double support
  EXPECT_EQ(wall.cam_weight_double_support, 0.3);
  EXPECT_EQ(wall.weight_waist, c.weight_waist);
  EXPECT_EQ(wall.standing_hand_back_time, c.standing_hand_back_time);
  const OptimizerConfig hw =  // hardware_like.yaml -> wall.yaml -> optimizer.yaml
      core::loadConfig<OptimizerConfig>(std::string(TORO_CAM_CONFIG_DIR) + "/hardware_like.yaml");
  EXPECT_EQ(hw.cam_weight_double_support, wall.cam_weight_double_support);
  EXPECT_EQ(hw.kp_arms, c.kp_arms);
  EXPECT_EQ(c.waist_angular_velocity_limit, 2.0);
  EXPECT_EQ(c.arm_velocity_fraction, 0.5);
  EXPECT_EQ(c.dt_min, 1e-4);
  EXPECT_EQ(c.dt_max, 0.02);
  EXPECT_EQ(c.jacobian_regularization, 1e-12);
  EXPECT_EQ(c.qp_max_iterations, 50);
  EXPECT_EQ(c.standing_hand_back_time, 0.8);
  EXPECT_NE(c.source.find("optimizer.yaml"), std::string::npos);
}

TEST(CamConfig, ErrorsNameFileKeyAndLine) {
  const std::string t = toro::testing::readText(std::string(TORO_CAM_CONFIG_DIR) + "/optimizer.yaml");
  // Missing key: named with the line of its mapping.
  std::string e = errorOf(replacedOnce(t, "  rate: 10.0", "  # rate removed"));
  EXPECT_NE(e.find("bad.yaml: weights.rate (line " +
                   std::to_string(lineOf(t, "  waist: 10.0               # w of")) + "): required"),
            std::string::npos)
      << e;
  // Unknown key.
  const std::string with_extra =
      replacedOnce(t, "  arms: 1.0                 # w of", "  arms: 1.0\n  extra: 3\n  # w of");
  e = errorOf(with_extra);
  EXPECT_NE(e.find("bad.yaml: weights.extra (line " + std::to_string(lineOf(with_extra, "extra: 3")) +
                   "): unknown key"),
            std::string::npos)
      << e;
  e = errorOf(t + "surprise: 1\n");
  EXPECT_NE(e.find("bad.yaml: surprise (line"), std::string::npos) << e;
  // Out of range, wrong type.
  e = errorOf(replacedOnce(t, "waist: 10.0               # [1/s]", "waist: -1 # [1/s]"));
  EXPECT_NE(e.find("bad.yaml: kp.waist (line " +
                   std::to_string(lineOf(t, "waist: 10.0               # [1/s]")) + "): must be in"),
            std::string::npos)
      << e;
  e = errorOf(replacedOnce(t, "cam_double_support: 0.0", "cam_double_support: -0.1"));
  EXPECT_NE(e.find("bad.yaml: weights.cam_double_support (line " +
                   std::to_string(lineOf(t, "cam_double_support: 0.0")) + "): must be in"),
            std::string::npos)
      << e;
  e = errorOf(replacedOnce(t, "enabled: true", "enabled: maybe"));
  EXPECT_NE(e.find("bad.yaml: enabled (line " + std::to_string(lineOf(t, "enabled: true")) + ")"),
            std::string::npos)
      << e;
  e = errorOf(replacedOnce(t, "waist_angular_velocity: 2.0", "waist_angular_velocity: fast"));
  EXPECT_NE(e.find("bad.yaml: limits.waist_angular_velocity (line"), std::string::npos) << e;
  e = errorOf(replacedOnce(t, "max: 0.02", "max: 0.00001"));
  EXPECT_NE(e.find("bad.yaml: dt.max (line"), std::string::npos) << e;
  e = errorOf(replacedOnce(t, "qp_max_iterations: 50", "qp_max_iterations: 2.5"));
  EXPECT_NE(e.find("bad.yaml: qp_max_iterations (line"), std::string::npos) << e;
  e = errorOf(replacedOnce(t, "standing_hand_back_time: 0.8", "standing_hand_back_time: 0"));
  EXPECT_NE(e.find("bad.yaml: standing_hand_back_time (line"), std::string::npos) << e;
  e = errorOf(replacedOnce(t, "qp_max_iterations: 50", "qp_max_iterations: 2.5"));
  EXPECT_NE(e.find("bad.yaml: qp_max_iterations (line"), std::string::npos) << e;
  e = errorOf(replacedOnce(t, "dt:\n  min: 0.0001               # [s]\n  max: 0.02                 # [s]",
                           "dt: [0.0001, 0.02]"));
  EXPECT_NE(e.find("bad.yaml: dt (line " + std::to_string(lineOf(t, "dt:")) + "): expected a mapping"),
            std::string::npos)
      << e;
  e = errorOf("version: [1\n");
  EXPECT_NE(e.find("bad.yaml: YAML syntax error (line"), std::string::npos) << e;
  EXPECT_NE(errorOf("").find("bad.yaml: "), std::string::npos);
  // ConfigError is an invalid_argument: node exit code 2.
  toro::testing::expectErrorMentioning<std::invalid_argument>(
      [] { core::loadConfig<OptimizerConfig>("/no/such/dir/optimizer.yaml"); },
      {"/no/such/dir/optimizer.yaml: cannot open"});
}

// ======================================= (g) allocation =======================================

// Both double-support forms: eq. (9) an equality (optimizer.yaml) and weighted (wall.yaml, H changes per
// tick).
void expectStepsDoNotAllocate(const OptimizerConfig& cfg) {
  MotionOptimizer opt(robot(), cfg);
  const MotionInput base = makeInput(wallQ(), kAll, Phase::kHold);
  MotionInput in = base;
  MotionOutput out;
  long allocations = 0;
  std::array<int, 4> seen{};
  for (int k = 0; k < 400; ++k) {
    in = base;
    in.time = k * kDt;
    in.phase = k < 20 ? Phase::kHold : (k < 150 ? Phase::kPush : Phase::kRise);
    if (k >= 120) in.active_contacts = kFeet;                          // hand-over at 120
    if (k >= 100 && k < 120) in.active_contacts[3] = false;            // one hand first
    if (k >= 200 && k < 210) in.cam_ref = Eigen::Vector3d(0, 500, 0);  // infeasible
    if (k == 250) in.joint_position[2] = std::nan("");                 // bad estimate
    if (k == 260) in.joint_velocity_ref[20] = std::nan("");            // bad reference
    if (k >= 300) in.cam_ref = Eigen::Vector3d(0.0, -0.3 * std::sin(0.05 * k), 0.0);
    g_allocations = 0;
    g_counting = true;
    opt.step(in, out);
    g_counting = false;
    allocations += g_allocations.load();
    ++seen[static_cast<std::size_t>(out.status)];
  }
  g_allocations = 0;
  g_counting = true;
  opt.reset();
  g_counting = false;
  allocations += g_allocations.load();
  EXPECT_EQ(allocations, 0);
  for (int s = 0; s < 4; ++s)
    EXPECT_GT(seen[static_cast<std::size_t>(s)], 0) << toString(static_cast<MotionStatus>(s));
}

TEST(CamOptimizerAlloc, StepDoesNotAllocate) {
  expectStepsDoNotAllocate(shippedConfig());
}

TEST(CamOptimizerAlloc, StepWithEq9WeightedDoesNotAllocate) {
  expectStepsDoNotAllocate(wallConfig());
}

TEST(CamOptimizer, ConstructorRejectsBadConfiguration) {
  OptimizerConfig c = shippedConfig();
  c.dt_max = c.dt_min / 2;
  EXPECT_THROW(MotionOptimizer(robot(), c), std::invalid_argument);
  c = shippedConfig();
  c.jacobian_regularization = 0.0;
  EXPECT_THROW(MotionOptimizer(robot(), c), std::invalid_argument);
  for (const double wl : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    c = shippedConfig();
    c.cam_weight_double_support = wl;
    EXPECT_THROW(MotionOptimizer(robot(), c), std::invalid_argument) << wl;
  }
}

}  // namespace
}  // namespace toro::cam
