// Issue 3 proof: our forward dynamics M⁻¹(τ - h) agrees with Bullet's articulated-body algorithm
// (btMultiBody::computeAccelerationsArticulatedBodyAlgorithmMultiDof) on random states, floating base
// included, on toro.urdf and on random tree URDFs.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "toro/sim/multibody_builder.hpp"

namespace toro::sim {
namespace {

using namespace toro::model;
using toro::model::testing::forwardDynamicsAt;
using toro::model::testing::randomConfiguration;
using toro::model::testing::randomVector;

struct OracleResult {
  double max_relative_error = 0.0;
  int states = 0;
};

// Relative error ‖v̇_ours - v̇_bullet‖ / max(‖v̇_bullet‖, 1).
OracleResult compareWithBullet(const Model& model, int n_states, std::uint32_t seed) {
  MultiBodyRobot robot = buildMultiBody(model);
  AbaScratch scratch;
  Data data(model);
  std::mt19937 rng(seed);
  OracleResult res;
  Eigen::VectorXd vdot_bullet(model.nv), q_back(model.nq), v_back(model.nv);
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  for (int s = 0; s < n_states; ++s) {
    const Eigen::VectorXd q = randomConfiguration(model, rng);
    const Eigen::VectorXd v = randomVector(model.nv, rng, 2.0);
    Eigen::VectorXd tau = randomVector(model.nv, rng);
    for (int j = 0; j < model.njoints; ++j) {
      const double e = model.effort_limit(j);
      tau(model.jointIdxV(j)) *= std::isfinite(e) ? e : 50.0;
    }
    if (model.base_type == BaseType::kFloating) tau.head<6>() *= 100.0;  // external base wrench
    const Eigen::VectorXd vdot = forwardDynamicsAt(model, data, q, v, tau);

    setMultiBodyState(model, robot, q, v);
    getMultiBodyState(model, robot, q_back, v_back);
    EXPECT_LT((v_back - v).norm(), 1e-12 * (1.0 + v.norm()));
    if (model.base_type == BaseType::kFloating) {
      EXPECT_LT((q_back.head<3>() - q.head<3>()).norm(), 1e-12);
      EXPECT_NEAR(std::abs(q_back.segment<4>(3).dot(q.segment<4>(3))), 1.0, 1e-12);  // same rotation (±quat)
    }
    EXPECT_LT((q_back.tail(model.njoints) - q.tail(model.njoints)).norm(), 1e-15);
    // Geometry: Bullet's link frames (CoM, principal axes) coincide with ours.
    robot.body->forwardKinematics(world_to_local, local_origin);
    for (int b = 0; b < model.nbodies; ++b) {
      const Eigen::Isometry3d expected = data.body_pose[b] * robot.mapping.com_frame_in_body[b];
      const btVector3& o = local_origin[b];
      const btQuaternion& wl = world_to_local[b];
      const Eigen::Matrix3d R_bullet =
          Eigen::Quaterniond(wl.w(), wl.x(), wl.y(), wl.z()).toRotationMatrix().transpose();
      EXPECT_LT((Eigen::Vector3d(o.x(), o.y(), o.z()) - expected.translation()).norm(), 1e-12)
          << "body " << b;
      EXPECT_LT((R_bullet - expected.linear()).norm(), 1e-12) << "body " << b;
    }
    applyGeneralizedForces(model, robot, tau, /*with_gravity=*/true);
    computeBulletAccelerations(model, robot, scratch, vdot_bullet);
    const double err = (vdot - vdot_bullet).norm() / std::max(vdot_bullet.norm(), 1.0);
    res.max_relative_error = std::max(res.max_relative_error, err);
    EXPECT_LE(err, 1e-8) << "state " << s << "\nours:   " << vdot.transpose()
                         << "\nbullet: " << vdot_bullet.transpose();
    ++res.states;
  }
  return res;
}

TEST(BulletOracle, ToroUrdfFloatingBase) {
  ASSERT_TRUE(toro::model::testing::toroUrdfExists())
      << "toro.urdf not found at " << toro::model::testing::toroUrdfPath();
  const Model model = loadModelFromUrdfFile(toro::model::testing::toroUrdfPath());
  const OracleResult r = compareWithBullet(model, 200, 11);
  EXPECT_EQ(r.states, 200);
  std::cout << "toro.urdf: " << r.states << " states, max relative error " << r.max_relative_error << "\n";
}

TEST(BulletOracle, ToroUrdfFixedBase) {
  ASSERT_TRUE(toro::model::testing::toroUrdfExists())
      << "toro.urdf not found at " << toro::model::testing::toroUrdfPath();
  const Model model = loadModelFromUrdfFile(toro::model::testing::toroUrdfPath(), BaseType::kFixed);
  const OracleResult r = compareWithBullet(model, 50, 12);
  std::cout << "toro.urdf fixed base: max relative error " << r.max_relative_error << "\n";
}

TEST(BulletOracle, RandomTrees) {
  for (std::uint32_t seed = 0; seed < 12; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const BaseType base = seed % 4 == 3 ? BaseType::kFixed : BaseType::kFloating;
    const Model model = loadModelFromUrdfString(toro::model::testing::randomTreeUrdf(500 + seed), base,
                                                "random_" + std::to_string(seed));
    const OracleResult r = compareWithBullet(model, 20, seed);
    std::cout << "random tree " << seed << " (" << model.njoints << " joints, "
              << (base == BaseType::kFixed ? "fixed" : "floating") << "): max relative error "
              << r.max_relative_error << "\n";
  }
}

// The oracle must be able to fail: a model with a perturbed inertia disagrees with Bullet built
// from the unperturbed one.
TEST(BulletOracle, DetectsAWrongModel) {
  const Model model = loadModelFromUrdfString(toro::model::testing::randomTreeUrdf(777));
  Model wrong = model;
  wrong.body_inertia[3] *= 1.001;
  MultiBodyRobot robot = buildMultiBody(model);
  AbaScratch scratch;
  Data data(wrong);
  std::mt19937 rng(1);
  const Eigen::VectorXd q = randomConfiguration(model, rng);
  const Eigen::VectorXd v = randomVector(model.nv, rng);
  const Eigen::VectorXd tau = randomVector(model.nv, rng, 20.0);
  const Eigen::VectorXd vdot = forwardDynamicsAt(wrong, data, q, v, tau);
  Eigen::VectorXd vdot_bullet(model.nv);
  setMultiBodyState(model, robot, q, v);
  applyGeneralizedForces(model, robot, tau, true);
  computeBulletAccelerations(model, robot, scratch, vdot_bullet);
  EXPECT_GT((vdot - vdot_bullet).norm() / std::max(vdot_bullet.norm(), 1.0), 1e-6);
}

}  // namespace
}  // namespace toro::sim
