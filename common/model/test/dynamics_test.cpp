// Dynamics: CRBA, RNEA, Coriolis, centroidal map, CoM coordinates, fixed-joint merging, energy.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace toro::model::testing {
namespace {

using Dynamics = ModelPropertyTest<7>;

// Body-by-body velocities from finite differences of the poses (independent of the algorithms).
struct FdBodyVelocities {
  std::vector<Eigen::Vector3d> com_velocity, angular_velocity;
};
FdBodyVelocities fdBodyVelocities(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Data dp(model), dm(model);
  kinematicsAtCentralPoints(model, q, v, dp, dm);
  FdBodyVelocities out;
  for (int b = 0; b < model.nbodies; ++b) {
    out.com_velocity.push_back((dp.body_pose[b] * model.body_com[b] - dm.body_pose[b] * model.body_com[b]) /
                               (2 * kFdStep));
    out.angular_velocity.push_back(rotationLog(dp.body_pose[b].linear(), dm.body_pose[b].linear()) /
                                   (2 * kFdStep));
  }
  return out;
}

TEST_F(Dynamics, MassMatrixSymmetricPositiveDefiniteAndGivesKineticEnergy) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model);
    forwardKinematics(model, data, q, v);
    crba(model, data);
    EXPECT_LT((data.M - data.M.transpose()).norm(), 1e-12 * data.M.norm());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(data.M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    // ½ vᵀ M v against Σ ½ (m |ċ_i|² + ω_iᵀ I_i ω_i) with finite-difference body velocities.
    const FdBodyVelocities fd = fdBodyVelocities(model, q, v);
    double ke = 0.0;
    for (int b = 0; b < model.nbodies; ++b) {
      const Eigen::Matrix3d R = data.body_pose[b].linear();
      ke += 0.5 * model.body_mass[b] * fd.com_velocity[b].squaredNorm() +
            0.5 * fd.angular_velocity[b].dot(R * model.body_inertia[b] * R.transpose() *
                                             fd.angular_velocity[b]);
    }
    EXPECT_NEAR(0.5 * v.dot(data.M * v), ke, 1e-6 * (1.0 + ke));
    EXPECT_NEAR(kineticEnergy(model, data), ke, 1e-6 * (1.0 + ke));
  });
}

TEST_F(Dynamics, RneaEqualsMassMatrixTimesAccelerationPlusNonlinearEffects) {
  forRandomStates([&](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model);
    const Eigen::VectorXd a = randomVector(model.nv, rng, 3.0);
    forwardKinematics(model, data, q, v);
    crba(model, data);
    nonLinearEffects(model, data);
    const Eigen::VectorXd tau = rnea(model, data, a);
    EXPECT_LT((tau - (data.M * a + data.h)).norm(), 1e-9 * (1.0 + tau.norm()));
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv);
    EXPECT_LT((rnea(model, data, zero) - data.h).norm(), 1e-12 * (1.0 + data.h.norm()));
    // Gravity vector: RNEA with v = v̇ = 0, and the potential-energy gradient: g = ∂U/∂q along any v.
    forwardKinematics(model, data, q);
    computeGeneralizedGravity(model, data);
    Data dp(model), dm(model);
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    const double dU = (potentialEnergy(model, dp) - potentialEnergy(model, dm)) / (2 * kFdStep);
    EXPECT_NEAR(data.g.dot(v), dU, 1e-6 * (1.0 + std::abs(dU)));
    forwardKinematics(model, data, q, zero);
    EXPECT_LT((rnea(model, data, zero) - data.g).norm(), 1e-12 * (1.0 + data.g.norm()));
  });
}

TEST_F(Dynamics, CoriolisMatrixFactorsNonlinearEffectsAndMdotMinus2CIsSkew) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model), dp(model), dm(model);
    forwardKinematics(model, data, q, v);
    computeCoriolisMatrix(model, data);
    nonLinearEffects(model, data);
    computeGeneralizedGravity(model, data);
    EXPECT_LT((data.C * v - (data.h - data.g)).norm(), 1e-9 * (1.0 + data.h.norm()));
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    crba(model, dp);
    crba(model, dm);
    const Eigen::MatrixXd Mdot = (dp.M - dm.M) / (2 * kFdStep);
    const Eigen::MatrixXd N = Mdot - 2 * data.C;
    EXPECT_LT((N + N.transpose()).norm(), 1e-6 * (1.0 + Mdot.norm())) << "Ṁ - 2C not skew";
    // Christoffel consistency also implies Ṁ = C + Cᵀ.
    EXPECT_LT((Mdot - data.C - data.C.transpose()).norm(), 1e-6 * (1.0 + Mdot.norm()));
  });
}

TEST_F(Dynamics, CentroidalMapGivesBodyByBodyMomentumAndItsRate) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model), dp(model), dm(model);
    forwardKinematics(model, data, q, v);
    computeCentroidalMap(model, data);
    const Eigen::Vector3d c = data.com;
    const FdBodyVelocities fd = fdBodyVelocities(model, q, v);
    Vector6d hG = Vector6d::Zero();
    for (int b = 0; b < model.nbodies; ++b) {
      const Eigen::Vector3d cb = data.body_pose[b] * model.body_com[b];
      const Eigen::Matrix3d R = data.body_pose[b].linear();
      const Eigen::Vector3d p = model.body_mass[b] * fd.com_velocity[b];
      hG.head<3>() += p;
      hG.tail<3>() += (cb - c).cross(p) + R * model.body_inertia[b] * R.transpose() * fd.angular_velocity[b];
    }
    const Vector6d Agv = data.Ag * v;
    EXPECT_LT((Agv - hG).norm(), 1e-6 * (1.0 + hG.norm()));
    computeCentroidalMapTimeVariation(model, data);
    EXPECT_LT((data.hg - Agv).norm(), 1e-10 * (1.0 + hG.norm()));
    // Ȧg v by finite differences of Ag(q(t)) v.
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    computeCentroidalMap(model, dp);
    computeCentroidalMap(model, dm);
    const Vector6d fd_rate = (dp.Ag - dm.Ag) * v / (2 * kFdStep);
    EXPECT_LT((data.dAg_v - fd_rate).norm(), 1e-5 * (1.0 + fd_rate.norm()));
  });
}

TEST_F(Dynamics, CentroidalCoordinatesOfPaperEquation1) {
  for (const auto& [name, model] : models) {
    if (model.base_type != BaseType::kFloating) continue;
    SCOPED_TRACE(name);
    Data data(model), dp(model), dm(model);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = randomConfiguration(model, rng);
      const Eigen::VectorXd v = randomVector(model.nv, rng);
      const Eigen::VectorXd a = randomVector(model.nv, rng);
      auto all = [&](Data& d, const Eigen::VectorXd& qq) {
        forwardKinematics(model, d, qq, v);
        crba(model, d);
        nonLinearEffects(model, d);
        computeGeneralizedGravity(model, d);
        computeCoriolisMatrix(model, d);
        centerOfMassJacobian(model, d);
        computeCentroidalCoordinates(model, d);
      };
      all(data, q);
      const int nv = model.nv;
      const double m = model.total_mass;
      EXPECT_LT((data.T * data.Tinv - Eigen::MatrixXd::Identity(nv, nv)).norm(), 1e-12);
      // (ν_c, q̇) = T v: first block is the CoM velocity, second the base angular velocity.
      const Eigen::VectorXd nu = data.T * v;
      EXPECT_LT((nu.head<3>() - data.Jcom * v).norm(), 1e-12);
      EXPECT_LT((nu.segment<3>(3) - v.segment<3>(3)).norm(), 1e-15);
      const Eigen::MatrixXd Mc_dense = data.Tinv.transpose() * data.M * data.Tinv;
      EXPECT_LT((data.Mc - Mc_dense).norm(), 1e-10 * data.M.norm());
      // CoM decoupling: the linear momentum is m ẋ_c.
      EXPECT_LT((data.Mc.topLeftCorner<3, 3>() - m * Eigen::Matrix3d::Identity()).norm(), 1e-10 * m);
      EXPECT_LT(data.Mc.block(0, 3, 3, nv - 3).norm(), 1e-10 * m);
      // Gravity only on the CoM coordinates: (-w_g, 0) with w_g = (m g0, 0).
      Eigen::VectorXd gc_expected = Eigen::VectorXd::Zero(nv);
      gc_expected.head<3>() = -m * model.gravity;
      EXPECT_LT((data.gc - gc_expected).norm(), 1e-9 * m);
      // Dynamics in the new coordinates: Mc ν̇ + hc = T^-T (M v̇ + h), ν̇ = T v̇ + Ṫ v.
      const CentralPoints at = centralPoints(model, q, v);
      all(dp, at.plus);
      all(dm, at.minus);
      const Eigen::MatrixXd Tdot = (dp.T - dm.T) / (2 * kFdStep);
      const Eigen::VectorXd nudot = data.T * a + Tdot * v;
      const Eigen::VectorXd lhs = data.Mc * nudot + data.hc;
      const Eigen::VectorXd rhs = data.Tinv.transpose() * (data.M * a + data.h);
      EXPECT_LT((lhs - rhs).norm(), 1e-6 * (1.0 + rhs.norm()));
      EXPECT_LT((data.Cc * nu + data.gc - data.hc).norm(), 1e-9 * (1.0 + data.hc.norm()));
      const Eigen::MatrixXd Mcdot = (dp.Mc - dm.Mc) / (2 * kFdStep);
      const Eigen::MatrixXd N = Mcdot - 2 * data.Cc;
      EXPECT_LT((N + N.transpose()).norm(), 1e-6 * (1.0 + Mcdot.norm())) << "Ṁc - 2Cc not skew";
      // A Jacobian expressed in (ν_c, q̇): J v == (J T^-1)(T v).
      Eigen::MatrixXd J(6, nv), Jc(6, nv);
      frameJacobian(model, data, static_cast<int>(model.frames.size()) - 1, J);
      rightMultiplyTinv(model, data, J, Jc);
      EXPECT_LT((Jc * nu - J * v).norm(), 1e-12 * (1.0 + (J * v).norm()));
      EXPECT_LT((Jc - J * data.Tinv).norm(), 1e-12 * (1.0 + J.norm()));
    }
  }
}

TEST(FixedJoints, MergedModelEqualsLockedJointModel) {
  // A fixed joint must behave like a movable joint held at zero: M and h are the sub-blocks of the
  // model where those joints move.
  for (std::uint32_t seed = 0; seed < 8; ++seed) {
    RandomUrdfOptions opts;
    opts.fixed_fraction = 0.0;
    const std::string fixed_names = "joint2,joint5,joint9";
    const Model full = loadModelFromUrdfString(randomTreeUrdf(seed, opts));
    const Model merged = loadModelFromUrdfString(randomTreeUrdfWithFixed(seed, fixed_names, opts));
    ASSERT_EQ(merged.njoints, full.njoints - 3);
    EXPECT_NEAR(merged.total_mass, full.total_mass, 1e-12);
    EXPECT_EQ(merged.frames.size(), full.frames.size());
    std::mt19937 rng(seed);
    Data df(full), dm(merged);
    const Eigen::VectorXd qm = randomConfiguration(merged, rng);
    const Eigen::VectorXd vm = randomVector(merged.nv, rng);
    Eigen::VectorXd qf = neutral(full), vf = Eigen::VectorXd::Zero(full.nv);
    qf.head<7>() = qm.head<7>();
    vf.head<6>() = vm.head<6>();
    std::vector<int> map;  // merged v index -> full v index
    for (int i = 0; i < 6; ++i) map.push_back(i);
    for (int j = 0; j < merged.njoints; ++j) {
      const int jf = full.jointId(merged.joint_names[j]);
      qf(full.jointIdxQ(jf)) = qm(merged.jointIdxQ(j));
      vf(full.jointIdxV(jf)) = vm(merged.jointIdxV(j));
      map.push_back(full.jointIdxV(jf));
    }
    for (const char* locked : {"joint2", "joint5", "joint9"}) qf(full.jointIdxQ(full.jointId(locked))) = 0.0;
    forwardKinematics(full, df, qf, vf);
    forwardKinematics(merged, dm, qm, vm);
    crba(full, df);
    crba(merged, dm);
    nonLinearEffects(full, df);
    nonLinearEffects(merged, dm);
    for (int i = 0; i < merged.nv; ++i) {
      EXPECT_NEAR(dm.h(i), df.h(map[i]), 1e-9 * (1.0 + df.h.norm()));
      for (int k = 0; k < merged.nv; ++k) EXPECT_NEAR(dm.M(i, k), df.M(map[i], map[k]), 1e-10 * df.M.norm());
    }
    for (size_t f = 0; f < merged.frames.size(); ++f) {
      const int ff = full.frameId(merged.frames[f].name);
      EXPECT_LT((dm.frame_pose[f].matrix() - df.frame_pose[ff].matrix()).norm(), 1e-12);
    }
  }
}

// Free fall: no torque, gravity on. Total energy must be conserved by the exact dynamics, so an RK4
// integration with a small step keeps it to within the integrator's (tiny) error.
TEST_F(Dynamics, EnergyConservedInFreeFall) {
  forRandomStates(
      [](const Model& model, const Eigen::VectorXd& q0, const Eigen::VectorXd& v0) {
        Data data(model);
        const int nq = model.nq, nv = model.nv;
        Eigen::VectorXd q = q0;
        Eigen::VectorXd v = v0;
        const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);
        auto accel = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& vv) {
          return forwardDynamicsAt(model, data, qq, vv, zero);
        };
        auto energy = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& vv) {
          forwardKinematics(model, data, qq, vv);
          return kineticEnergy(model, data) + potentialEnergy(model, data);
        };
        const double e0 = energy(q, v);
        forwardKinematics(model, data, q, v);
        const double ke0 = kineticEnergy(model, data);
        const double dt = 2e-4;
        Eigen::VectorXd qt(nq);
        double max_drift = 0.0;
        for (int step = 0; step < 1500; ++step) {
          const Eigen::VectorXd a1 = accel(q, v);
          const Eigen::VectorXd v1 = v;
          integrate(model, q, v1, 0.5 * dt, qt);
          const Eigen::VectorXd v2 = v + 0.5 * dt * a1;
          const Eigen::VectorXd a2 = accel(qt, v2);
          integrate(model, q, v2, 0.5 * dt, qt);
          const Eigen::VectorXd v3 = v + 0.5 * dt * a2;
          const Eigen::VectorXd a3 = accel(qt, v3);
          integrate(model, q, v3, dt, qt);
          const Eigen::VectorXd v4 = v + dt * a3;
          const Eigen::VectorXd a4 = accel(qt, v4);
          integrate(model, q, (v1 + 2 * v2 + 2 * v3 + v4) / 6.0, dt, q);
          v += dt * (a1 + 2 * a2 + 2 * a3 + a4) / 6.0;
          max_drift = std::max(max_drift, std::abs(energy(q, v) - e0));
        }
        // Scale: kinetic energy plus the work gravity does over the motion (both of order ke0 + m g h).
        const double scale = ke0 + model.total_mass * 9.81 * 0.1;
        EXPECT_LT(max_drift, 1e-7 * scale) << "energy drift " << max_drift << " J";
      },
      1);
}

}  // namespace
}  // namespace toro::model::testing
