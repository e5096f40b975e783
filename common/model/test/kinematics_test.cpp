// Kinematics against finite differences along q(t) = integrate(q, v, t) (v constant, so v̇ = 0).
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "toro/core/robot_layout.hpp"

namespace toro::model::testing {
namespace {

using Kinematics = ModelPropertyTest<42>;

TEST_F(Kinematics, FrameJacobianMatchesFiniteDifferenceOfPoses) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model), dp(model), dm(model);
    Eigen::MatrixXd J(6, model.nv);
    forwardKinematics(model, data, q, v);
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    for (int f = 0; f < static_cast<int>(model.frames.size()); ++f) {
      frameJacobian(model, data, f, J);
      const Vector6d Jv = J * v;
      Vector6d fd;
      fd.head<3>() = (dp.frame_pose[f].translation() - dm.frame_pose[f].translation()) / (2 * kFdStep);
      fd.tail<3>() = rotationLog(dp.frame_pose[f].linear(), dm.frame_pose[f].linear()) / (2 * kFdStep);
      EXPECT_LT((Jv - fd).norm(), 1e-6 * (1.0 + fd.norm())) << "frame " << model.frames[f].name;
      EXPECT_LT((frameVelocity(model, data, f) - fd).norm(), 1e-6 * (1.0 + fd.norm()))
          << model.frames[f].name;
    }
  });
}

TEST_F(Kinematics, JdotTimesVMatchesFiniteDifferenceOfJv) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model), dp(model), dm(model);
    Eigen::MatrixXd Jp(6, model.nv), Jm(6, model.nv);
    forwardKinematics(model, data, q, v);
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    for (int f = 0; f < static_cast<int>(model.frames.size()); ++f) {
      frameJacobian(model, dp, f, Jp);
      frameJacobian(model, dm, f, Jm);
      const Vector6d fd = (Jp - Jm) * v / (2 * kFdStep);
      const Vector6d jdv = frameClassicalAccelerationBias(model, data, f);
      EXPECT_LT((jdv - fd).norm(), 1e-5 * (1.0 + fd.norm())) << "frame " << model.frames[f].name;
    }
  });
}

TEST_F(Kinematics, CenterOfMassJacobianAndVelocityMatchFiniteDifferences) {
  forRandomStates([](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    Data data(model), dp(model), dm(model);
    forwardKinematics(model, data, q, v);
    kinematicsAtCentralPoints(model, q, v, dp, dm);
    // Independent CoM: mass-weighted link CoMs from the frames and the model's merged bodies.
    Eigen::Vector3d mc = Eigen::Vector3d::Zero();
    for (int b = 0; b < model.nbodies; ++b)
      mc += model.body_mass[b] * (data.body_pose[b] * model.body_com[b]);
    EXPECT_LT((centerOfMass(model, data) - mc / model.total_mass).norm(), 1e-12);
    const Eigen::Vector3d fd = (centerOfMass(model, dp) - centerOfMass(model, dm)) / (2 * kFdStep);
    centerOfMassJacobian(model, data);
    EXPECT_LT((data.Jcom * v - fd).norm(), 1e-6 * (1.0 + fd.norm()));
    centerOfMass(model, data);
    EXPECT_LT((data.com_velocity - fd).norm(), 1e-6 * (1.0 + fd.norm()));
  });
}

TEST_F(Kinematics, IntegrateAndDifferenceAreInverse) {
  forRandomStates(
      [](const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
        Eigen::VectorXd q1(model.nq), d(model.nv);
        integrate(model, q, v, 0.3, q1);
        difference(model, q, q1, d);
        EXPECT_LT((d - 0.3 * v).norm(), 1e-12);
        if (model.base_type == BaseType::kFloating) {
          // The orientation moves by exp(dt [ω]×) on the left (world angular velocity).
          const Eigen::Quaterniond a(q(6), q(3), q(4), q(5)), b(q1(6), q1(3), q1(4), q1(5));
          const Eigen::Matrix3d expected =
              Eigen::AngleAxisd(0.3 * v.segment<3>(3).norm(), v.segment<3>(3).normalized())
                  .toRotationMatrix() *
              a.toRotationMatrix();
          EXPECT_LT((b.toRotationMatrix() - expected).norm(), 1e-12);
          EXPECT_NEAR(q1.segment<4>(3).norm(), 1.0, 1e-14);
        }
      },
      1);
}

TEST(ModelLayout, ToroJointOrderIsFileOrderDepthFirst) {
  ASSERT_TRUE(toroUrdfExists()) << "toro.urdf not found at " << toroUrdfPath();
  const Model model = loadModelFromUrdfFile(toroUrdfPath());
  const std::vector<std::string> expected(toro::kJointNames.begin(), toro::kJointNames.end());
  EXPECT_EQ(model.joint_names, expected);
  EXPECT_EQ(model.nq, 7 + 27);
  EXPECT_EQ(model.nv, 6 + 27);
  EXPECT_NEAR(model.total_mass, 79.2, 0.05);
  for (int b = 1; b < model.nbodies; ++b) EXPECT_LT(model.parent[b], b);
}

TEST(ModelLayout, RandomTreeJointsFollowDepthFirstFileOrder) {
  // Depth-first order: every body's subtree is a contiguous index range starting at the body.
  RandomUrdfOptions no_fixed;
  no_fixed.fixed_fraction = 0.0;  // with fixed joints, merged links interleave their children (still DFS)
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const Model model = loadModelFromUrdfString(randomTreeUrdf(seed, no_fixed));
    std::vector<int> last(model.nbodies);
    for (int b = model.nbodies - 1; b >= 0; --b) {
      last[b] = std::max(last[b], b);
      if (b > 0) last[model.parent[b]] = std::max(last[model.parent[b]], last[b]);
    }
    for (int b = 1; b < model.nbodies; ++b) {
      EXPECT_LT(model.parent[b], b);
      // contiguity: the next body after b's subtree is not a descendant of b
      if (last[b] + 1 < model.nbodies) {
        int a = last[b] + 1;
        while (a > b) a = model.parent[a];
        EXPECT_NE(a, b);
      }
    }
    // Movable joints keep their relative file order among siblings: joint names increase among
    // children of the same parent.
    for (int b = 1; b < model.nbodies; ++b)
      for (int c = b + 1; c < model.nbodies; ++c)
        if (model.parent[b] == model.parent[c]) {
          EXPECT_LT(std::stoi(model.joint_names[b - 1].substr(5)),
                    std::stoi(model.joint_names[c - 1].substr(5)));
        }
  }
}

}  // namespace
}  // namespace toro::model::testing
