// Whole-body IK on the project's robot: every scenario solves, and the solution is checked with the
// model's own forward kinematics (not with the solver's internal bookkeeping).
#include <toro/core/robot_layout.hpp>
#include <toro/model/model.hpp>
#include <toro/posture/scenario.hpp>
#include <toro/posture/solver.hpp>
#include <toro/testing/errors.hpp>

#include <gtest/gtest.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using toro::posture::PostureSolution;
using toro::posture::PostureSolver;
using toro::posture::Scenario;
using toro::posture::ScenarioError;
namespace tm = toro::model;

const std::string kDir = TORO_POSTURE_SCENARIO_DIR;
constexpr double kDeg = M_PI / 180.0;

const tm::Model& robot() {
  static const tm::Model m = tm::loadModelFromUrdfFile(TORO_URDF_PATH);
  return m;
}

double joint(const PostureSolution& s, const std::string& name) {
  return s.q(robot().jointIdxQ(robot().jointId(name)));
}

// Checks every hard task and bound of `sc` on `sol` with an independent FK pass.
void expectSolves(const Scenario& sc, const PostureSolution& sol) {
  SCOPED_TRACE(sc.name);
  const tm::Model& m = robot();
  ASSERT_EQ(sol.q.size(), m.nq);
  EXPECT_TRUE(sol.converged);
  for (const auto& r : sol.residuals) {
    EXPECT_LT(r.value, 1e-3) << r.name;  // the requirement: every task residual below 1 mm (or 1 mrad)
    EXPECT_LT(r.value, 1e-5) << r.name;  // what the solver actually reaches
  }
  EXPECT_NEAR(sol.q.segment<4>(3).norm(), 1.0, 1e-12);
  for (int j = 0; j < m.njoints; ++j) {
    const double q = sol.q(m.jointIdxQ(j));
    EXPECT_GE(q, m.lower_position_limit(j) + sc.solver.limit_margin - 1e-9) << m.joint_names[j];
    EXPECT_LE(q, m.upper_position_limit(j) - sc.solver.limit_margin + 1e-9) << m.joint_names[j];
  }

  tm::Data d(m);
  tm::forwardKinematics(m, d, sol.q);
  for (const auto& f : sc.feet) {
    const Eigen::Isometry3d& X = tm::framePose(m, d, m.frameId(f.frame));
    EXPECT_LT((X.translation() - f.position).norm(), 1e-5) << f.frame;
    EXPECT_NEAR(X.translation().z(), 0.0, 1e-5) << f.frame << " is not on the ground";
    EXPECT_GT(X.linear().col(2).dot(Eigen::Vector3d::UnitZ()), std::cos(1e-5)) << f.frame << " is not flat";
    EXPECT_GT(X.linear().col(0).dot(Eigen::Vector3d::UnitX()), std::cos(1e-5))
        << f.frame << " does not head +x";
  }
  const Eigen::Vector3d com = tm::centerOfMass(m, d);
  for (int a = 0; a < 3; ++a) {
    if (sc.com_axes[static_cast<std::size_t>(a)]) {
      EXPECT_NEAR(com(a), sc.com(a), 1e-5) << "CoM axis " << a;
    }
  }
  for (const auto& h : sc.hands) {
    EXPECT_LT((tm::framePose(m, d, m.frameId(h.frame)).translation() - h.position).norm(), 1e-5) << h.frame;
  }
  // Human-like: trunk within 50 deg of upright, head above the pelvis, mirrored limbs nearly mirrored.
  const Eigen::Matrix3d R_torso = tm::framePose(m, d, m.frameId("torso")).linear();
  EXPECT_GT(R_torso.col(2).z(), std::cos(50 * kDeg));
  EXPECT_GT(tm::framePose(m, d, m.frameId("head")).translation().z(),
            tm::framePose(m, d, m.frameId("pelvis")).translation().z() + 0.25);
  for (int j = 0; j < m.njoints; ++j) {
    const std::string& n = m.joint_names[static_cast<std::size_t>(j)];
    if (n.rfind("r_", 0) != 0) continue;
    EXPECT_NEAR(joint(sol, n), joint(sol, "l_" + n.substr(2)), 3 * kDeg) << n;
  }
}

PostureSolution solveFile(const std::string& file, Scenario* out = nullptr) {
  const Scenario sc = toro::core::loadConfig<toro::posture::Scenario>(kDir + "/" + file);
  if (out) *out = sc;
  return PostureSolver(robot()).solve(sc);
}

}  // namespace

TEST(posture_solver, WallLean) {
  Scenario sc;
  const PostureSolution s = solveFile("wall.yaml", &sc);
  expectSolves(sc, s);
  for (const char* e : {"r_elbow", "l_elbow"})
    EXPECT_GT(joint(s, e), 40 * kDeg) << "above the singularity threshold";
  for (const char* k : {"r_knee", "l_knee"}) EXPECT_GT(joint(s, k), 20 * kDeg);
}

TEST(posture_solver, ChairSitting) {
  Scenario sc;
  const PostureSolution s = solveFile("chair.yaml", &sc);
  expectSolves(sc, s);
  for (const char* k : {"r_knee", "l_knee"}) EXPECT_GT(joint(s, k), 60 * kDeg) << "seated knees are flexed";
  for (const char* h : {"r_hip_pitch", "l_hip_pitch"})
    EXPECT_LT(joint(s, h), -60 * kDeg) << "seated hips are flexed";
  for (const char* e : {"r_elbow", "l_elbow"}) EXPECT_GT(joint(s, e), 40 * kDeg);
  // The pelvis is behind the feet and above the knees (it rests on a seat).
  tm::Data d(robot());
  tm::forwardKinematics(robot(), d, s.q);
  const Eigen::Vector3d pelvis = tm::framePose(robot(), d, robot().frameId("pelvis")).translation();
  const Eigen::Vector3d knee = tm::framePose(robot(), d, robot().frameId("r_shank")).translation();
  EXPECT_LT(pelvis.x(), -0.15);
  EXPECT_GT(pelvis.z(), knee.z());
}

TEST(posture_solver, HardwareLike) {
  Scenario sc;
  const PostureSolution s = solveFile("hardware_like.yaml", &sc);
  expectSolves(sc, s);
  for (const char* e : {"r_elbow", "l_elbow"}) EXPECT_GT(joint(s, e), 40 * kDeg);
}

TEST(posture_solver, NominalStandingFromFileAndBuiltIn) {
  Scenario sc;
  const PostureSolution file = solveFile("stand.yaml", &sc);
  expectSolves(sc, file);
  const PostureSolution builtin = PostureSolver(robot()).solve(toro::posture::standingScenario());
  expectSolves(toro::posture::standingScenario(), builtin);
  EXPECT_LT((file.q - builtin.q).lpNorm<Eigen::Infinity>(), 1e-9);
  // Slightly bent knees, so the CoM is lower than at q = 0 (0.9984 m above the soles, robot README) but
  // still above the middle of the feet.
  for (const char* k : {"r_knee", "l_knee"}) {
    EXPECT_GT(joint(file, k), 10 * kDeg);
    EXPECT_LT(joint(file, k), 45 * kDeg);
  }
  const double h = toro::posture::comHeightAboveSoles(robot(), file.q);
  EXPECT_LT(h, 0.9984);
  EXPECT_GT(h, 0.90);
  EXPECT_NEAR(file.com.x(), 0.0, 1e-6);
  EXPECT_NEAR(file.com.y(), 0.0, 1e-6);
}

// The shipped problems are their own mirror images and so are their solutions (up to toro.urdf's twins
// differing by 0.2 mm: the wall's shoulder yaw twins by 1.5 deg); the wall's start with the CoM 6 cm further
// back is one too, but its solution broke
// the symmetry on a joint limit (the start-posture grid's -6 cm cell, 2026-12-18): mirrorAsymmetry says so.
TEST(posture_solver, MirrorSymmetricProblemsHaveMirrorSymmetricSolutionsUnlessALimitBreaksIt) {
  for (const char* f : {"wall.yaml", "chair.yaml", "hardware_like.yaml", "stand.yaml"}) {
    Scenario sc;
    const PostureSolution s = solveFile(f, &sc);
    EXPECT_TRUE(toro::posture::mirrorSymmetric(sc)) << f;
    EXPECT_LT(s.asymmetry.value, 2.0 * kDeg) << f << ": " << s.asymmetry.where;
    EXPECT_NEAR(s.asymmetry.value, toro::posture::mirrorAsymmetry(robot(), s.q).value, 1e-15);
  }
  Scenario back = toro::core::loadConfig<Scenario>(kDir + "/wall.yaml");
  back.com.x() -= 0.06;
  ASSERT_TRUE(toro::posture::mirrorSymmetric(back));
  const PostureSolution s = PostureSolver(robot()).solve(back);
  EXPECT_TRUE(s.converged) << "the targets are met: only the symmetry is lost";
  EXPECT_GT(s.asymmetry.value, 10.0 * kDeg) << s.asymmetry.where;

  // What is not a mirror image: a hand moved sideways, a joint's nominal value on one side only, a
  // pelvis with nominal roll, a CoM target off the middle.
  Scenario sc = toro::core::loadConfig<Scenario>(kDir + "/wall.yaml");
  Scenario moved = sc;
  moved.hands[0].position.y() += 0.01;
  EXPECT_FALSE(toro::posture::mirrorSymmetric(moved));
  Scenario one_side = sc;
  one_side.nominal_joints.emplace_back("r_wrist_yaw", 0.2);
  EXPECT_FALSE(toro::posture::mirrorSymmetric(one_side));
  Scenario rolled = sc;
  rolled.nominal_base_rpy.x() = 0.1;
  EXPECT_FALSE(toro::posture::mirrorSymmetric(rolled));
  Scenario off = sc;
  off.com.y() = 0.02;
  EXPECT_FALSE(toro::posture::mirrorSymmetric(off));
}

TEST(posture_solver, NominalOutsideTheLimitsStillGivesAnInsideSolution) {
  Scenario sc = toro::posture::standingScenario();
  sc.name = "limits";
  sc.nominal_joints = {
      {"r_knee", -30 * kDeg}, {"l_knee", -30 * kDeg}, {"r_elbow", 170 * kDeg}, {"l_elbow", 170 * kDeg}};
  const PostureSolution s = PostureSolver(robot()).solve(sc);
  expectSolves(sc, s);
  EXPECT_NEAR(joint(s, "r_knee"), sc.solver.limit_margin, 1e-9) << "pulled onto the knee stop";
  EXPECT_NEAR(joint(s, "r_elbow"),
              robot().upper_position_limit(robot().jointId("r_elbow")) - sc.solver.limit_margin, 1e-9);
}

TEST(posture_solver, UnreachableTargetReportsResidualWithoutThrowing) {
  Scenario sc = toro::core::loadConfig<toro::posture::Scenario>(kDir + "/wall.yaml");
  sc.hands[0].position = Eigen::Vector3d(3.0, -0.3, 1.0);
  sc.solver.max_iterations = 60;
  const PostureSolution s = PostureSolver(robot()).solve(sc);
  EXPECT_FALSE(s.converged);
  EXPECT_GT(s.max_position_residual, 1.0);
  for (int j = 0; j < robot().njoints; ++j) {
    EXPECT_GE(s.q(robot().jointIdxQ(j)), robot().lower_position_limit(j));
    EXPECT_LE(s.q(robot().jointIdxQ(j)), robot().upper_position_limit(j));
  }
}

TEST(posture_solver, UnknownNamesAreReportedWithTheScenarioSource) {
  Scenario sc = toro::posture::standingScenario();
  sc.source = "my.yaml";
  sc.feet[1].frame = "left_sole";
  const auto solve = [&] { PostureSolver(robot()).solve(sc); };
  toro::testing::expectErrorMentioning<ScenarioError>(solve, {"my.yaml", "feet[1].frame", "left_sole"});
  sc = toro::posture::standingScenario();
  sc.nominal_joints.emplace_back("r_kne", 0.3);
  toro::testing::expectErrorMentioning<ScenarioError>(solve, {"r_kne"});
}

TEST(posture_solver, FixedBaseModelIsRefused) {
  const tm::Model fixed = tm::loadModelFromUrdfFile(TORO_URDF_PATH, tm::BaseType::kFixed);
  EXPECT_THROW(PostureSolver{fixed}, ScenarioError);
}

// ---------------------------------------------------------------------------------------------------
// Self-clearance of the shipped postures, from the URDF collision primitives: cylinders as capsules
// (conservative), spheres, boxes. The pairs are the ones a multi-contact posture could plausibly get wrong.
namespace {

struct Shape {
  enum Kind { kCapsule, kBox } kind = kCapsule;
  Eigen::Vector3d a, b;  // capsule segment (world)
  double radius = 0;
  Eigen::Isometry3d box_pose;  // box centre pose (world)
  Eigen::Vector3d half;        // box half extents
};

Shape shapeOf(const urdf::ModelInterface& urdf_model, const tm::Data& d, const std::string& link) {
  const auto l = urdf_model.getLink(link);
  EXPECT_TRUE(l && !l->collision_array.empty()) << link;
  const auto& c = *l->collision_array.front();
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  local.translation() << c.origin.position.x, c.origin.position.y, c.origin.position.z;
  local.linear() =
      Eigen::Quaterniond(c.origin.rotation.w, c.origin.rotation.x, c.origin.rotation.y, c.origin.rotation.z)
          .toRotationMatrix();
  const Eigen::Isometry3d X = tm::framePose(robot(), d, robot().frameId(link)) * local;
  Shape s;
  switch (c.geometry->type) {
    case urdf::Geometry::CYLINDER: {
      const auto& g = static_cast<const urdf::Cylinder&>(*c.geometry);
      s.a = X * Eigen::Vector3d(0, 0, -g.length / 2);
      s.b = X * Eigen::Vector3d(0, 0, g.length / 2);
      s.radius = g.radius;
      break;
    }
    case urdf::Geometry::SPHERE:
      s.a = s.b = X.translation();
      s.radius = static_cast<const urdf::Sphere&>(*c.geometry).radius;
      break;
    case urdf::Geometry::BOX: {
      const auto& g = static_cast<const urdf::Box&>(*c.geometry);
      s.kind = Shape::kBox;
      s.box_pose = X;
      s.half = Eigen::Vector3d(g.dim.x, g.dim.y, g.dim.z) / 2;
      break;
    }
    default:
      ADD_FAILURE() << link << ": unexpected collision geometry";
  }
  return s;
}

double pointBoxDistance(const Eigen::Vector3d& p, const Shape& box) {
  const Eigen::Vector3d local = box.box_pose.inverse() * p;
  return (local.cwiseAbs() - box.half).cwiseMax(0.0).norm();
}

// Clearance (negative = penetration) between a capsule and a capsule or box, by dense sampling of the
// capsule's segment (accurate to about the sampling step times the segment length, well under 1 mm).
double clearance(const Shape& cap, const Shape& other) {
  double best = std::numeric_limits<double>::infinity();
  constexpr int kSamples = 200;
  for (int i = 0; i <= kSamples; ++i) {
    const Eigen::Vector3d p = cap.a + (cap.b - cap.a) * (static_cast<double>(i) / kSamples);
    double dist = 0;
    if (other.kind == Shape::kBox) {
      dist = pointBoxDistance(p, other);
    } else {
      const Eigen::Vector3d ab = other.b - other.a;
      const double t =
          ab.squaredNorm() > 0 ? std::clamp((p - other.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      dist = (p - (other.a + t * ab)).norm() - other.radius;
    }
    best = std::min(best, dist - cap.radius);
  }
  return best;
}

}  // namespace

TEST(posture_solver, ShippedPosturesKeepTheLimbsClearOfTheBody) {
  const auto urdf_model = urdf::parseURDFFile(TORO_URDF_PATH);
  ASSERT_NE(urdf_model, nullptr);
  struct Pair {
    const char* limb;  // capsule or sphere
    const char* body;
  };
  const std::vector<Pair> pairs = {
      {"r_hand", "r_thigh"},    {"l_hand", "l_thigh"},    {"r_hand", "torso"},      {"l_hand", "torso"},
      {"r_hand", "pelvis"},     {"l_hand", "pelvis"},     {"r_hand", "r_shank"},    {"l_hand", "l_shank"},
      {"r_forearm", "r_thigh"}, {"l_forearm", "l_thigh"}, {"r_forearm", "torso"},   {"l_forearm", "torso"},
      {"r_forearm", "pelvis"},  {"l_forearm", "pelvis"},  {"r_upper_arm", "torso"}, {"l_upper_arm", "torso"},
      {"r_thigh", "l_thigh"},   {"r_shank", "l_shank"},   {"r_hand", "l_hand"},     {"head", "r_hand"},
  };
  for (const char* file : {"wall.yaml", "chair.yaml", "hardware_like.yaml", "stand.yaml"}) {
    SCOPED_TRACE(file);
    const PostureSolution s = solveFile(file);
    tm::Data d(robot());
    tm::forwardKinematics(robot(), d, s.q);
    for (const Pair& p : pairs) {
      const Shape limb = shapeOf(*urdf_model, d, p.limb);
      const Shape body = shapeOf(*urdf_model, d, p.body);
      ASSERT_EQ(limb.kind, Shape::kCapsule) << p.limb;
      EXPECT_GT(clearance(limb, body), 0.0) << p.limb << " penetrates " << p.body;
    }
  }
}

// What every consumer of toro_model + toro.urdf relies on: the model library reads the URDF in the
// project's joint order (common/robot/README.md) with the full 79.2 kg.
TEST(posture_solver, ModelReadsTheRobotInTheProjectJointOrder) {
  const std::vector<std::string> order(toro::kJointNames.begin(), toro::kJointNames.end());
  EXPECT_EQ(robot().joint_names, order);
  EXPECT_NEAR(robot().total_mass, 79.2, 1e-6);
  for (const char* f : {"r_sole", "l_sole", "r_hand_contact", "l_hand_contact", "imu"})
    EXPECT_GE(robot().findFrame(f), 0) << f;
}
