// Facts about common/robot/toro.urdf that the rest of the project relies on. The expected values come
// from the reference sheet (shared/robot/toro_reference_data.md §1, §1a, §3) and from the decisions in
// common/robot/README.md, never from the URDF itself.
#include <gtest/gtest.h>

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <toro/core/robot_layout.hpp>
#include <toro/testing/files.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace {

const std::string kUrdfPath = TORO_URDF_PATH;

// The project's joint order (common/robot/README.md), as every topic lays it out.
const std::vector<std::string> kJointOrder(toro::kJointNames.begin(), toro::kJointNames.end());

urdf::ModelInterfaceSharedPtr loadModel() {
  static urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(kUrdfPath);
  return model;
}

Eigen::Isometry3d toIso(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return t;
}

// Pose of a link's frame in the pelvis frame at q = 0.
Eigen::Isometry3d linkPoseAtZero(const urdf::ModelInterface& model, const std::string& link) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  urdf::LinkConstSharedPtr l = model.getLink(link);
  while (l && l->parent_joint) {
    t = toIso(l->parent_joint->parent_to_joint_origin_transform) * t;
    l = l->getParent();
  }
  return t;
}

struct JointAtZero {
  Eigen::Vector3d position;  // in the pelvis frame
  Eigen::Vector3d axis;      // in the pelvis frame
};

JointAtZero jointAtZero(const urdf::ModelInterface& model, const std::string& name) {
  urdf::JointConstSharedPtr j = model.getJoint(name);
  const Eigen::Isometry3d parent = linkPoseAtZero(model, j->parent_link_name);
  const Eigen::Isometry3d frame = parent * toIso(j->parent_to_joint_origin_transform);
  return {frame.translation(), frame.linear() * Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z)};
}

Eigen::Vector3d mirror(const Eigen::Vector3d& v) {
  return {v.x(), -v.y(), v.z()};
}
// A rotation axis is a pseudo-vector: its mirror image in the sagittal plane is (-x, y, -z).
Eigen::Vector3d mirrorAxis(const Eigen::Vector3d& a) {
  return {-a.x(), a.y(), -a.z()};
}

double totalMass(const urdf::ModelInterface& model) {
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  double m = 0.0;
  for (const auto& l : links) {
    if (l->inertial) m += l->inertial->mass;
  }
  return m;
}

}  // namespace

TEST(robot_urdf_facts, ParsesWithPelvisRoot) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr) << "urdfdom failed to parse " << kUrdfPath;
  EXPECT_EQ(model->getRoot()->name, "pelvis");
}

TEST(robot_urdf_facts, TwentySevenRevoluteJointsInProjectOrder) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  int revolute = 0;
  for (const auto& [name, j] : model->joints_) {
    if (j->type == urdf::Joint::REVOLUTE) ++revolute;
    EXPECT_TRUE(j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::FIXED) << name;
  }
  EXPECT_EQ(revolute, 27);

  // urdfdom keeps joints in a map; the file order is what the model library uses, so read it from the text.
  const std::string text = toro::testing::readText(kUrdfPath);
  const std::regex re(R"re(<joint\s+name="([^"]+)"\s+type="revolute")re");
  std::vector<std::string> order;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    order.push_back((*it)[1].str());
  EXPECT_EQ(order, kJointOrder);
}

TEST(robot_urdf_facts, TotalMassIs79p2kg) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  // Sheet §3.1: 28 links = 75.68905964 kg; two hands bring it to the published 79.2 kg.
  EXPECT_NEAR(totalMass(*model), 79.2, 0.2);
  EXPECT_NEAR(totalMass(*model), 79.2, 1e-6) << "hand masses were chosen to make the sum exact";
}

TEST(robot_urdf_facts, EveryInertiaIsPhysical) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  std::vector<urdf::LinkSharedPtr> links;
  model->getLinks(links);
  for (const auto& l : links) {
    if (!l->inertial) continue;
    const auto& in = *l->inertial;
    EXPECT_GT(in.mass, 0.0) << l->name << ": a massless frame must have no <inertial>";
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
    const Eigen::Vector3d p = es.eigenvalues();
    EXPECT_GT(p(0), 0.0) << l->name;
    EXPECT_LE(p(2), p(0) + p(1) + 1e-12) << l->name << " violates the triangle inequality";
  }
}

TEST(robot_urdf_facts, NamedFramesAreMasslessAndPresent) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const char* name : {"r_sole", "l_sole", "r_hand_contact", "l_hand_contact", "imu"}) {
    auto l = model->getLink(name);
    ASSERT_NE(l, nullptr) << name;
    EXPECT_EQ(l->inertial, nullptr) << name;
    ASSERT_NE(l->parent_joint, nullptr) << name;
    EXPECT_EQ(l->parent_joint->type, urdf::Joint::FIXED) << name;
  }
  EXPECT_EQ(model->getLink("imu")->getParent()->name, "pelvis");
}

TEST(robot_urdf_facts, KneesCannotHyperextend) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const char* knee : {"r_knee", "l_knee"}) {
    auto j = model->getJoint(knee);
    EXPECT_GE(j->limits->lower, 0.0) << knee;
    EXPECT_NEAR(j->limits->upper, 1.8326, 1e-9) << knee;
    // Positive knee = flexion: the ankle moves backward (-x) for a small +q.
    const JointAtZero k = jointAtZero(*model, knee);
    const Eigen::Vector3d ankle = jointAtZero(*model, std::string(knee).replace(2, 4, "ankle_roll")).position;
    const Eigen::Vector3d moved = Eigen::AngleAxisd(0.1, k.axis) * (ankle - k.position);
    EXPECT_LT(moved.x(), -0.01) << knee;
  }
}

// Sheet §1a: every joint's position and axis in the pelvis frame at q = 0 must be reproduced. The left
// hip roll, hip yaw and ankle roll axes are deliberately the negated sheet axes (mirror convention).
TEST(robot_urdf_facts, ZeroPoseKinematicsMatchTheSheet) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  struct Row {
    const char* name;
    std::array<double, 3> pos, axis;
  };
  const double s = 0.8660254;
  const std::vector<Row> rows = {
      {"r_hip_roll", {0, -0.1, -0.125479}, {1, 0, 0}},
      {"r_hip_pitch", {0, -0.135, -0.245479}, {0, 1, 0}},
      {"r_hip_yaw", {0, -0.135, -0.245479}, {0, 0, 1}},
      {"r_knee", {0, -0.135, -0.645379}, {0, 1, 0}},
      {"r_ankle_roll", {0, -0.11295, -1.045379}, {1, 0, 0}},
      {"r_ankle_pitch", {0, -0.11295, -1.065379}, {0, 1, 0}},
      {"l_hip_roll", {0, 0.1, -0.125479}, {-1, 0, 0}},  // sheet (1,0,0), flipped
      {"l_hip_pitch", {0, 0.135, -0.245479}, {0, 1, 0}},
      {"l_hip_yaw", {0, 0.135, -0.245479}, {0, 0, -1}},  // sheet (0,0,1), flipped
      {"l_knee", {0, 0.135, -0.645379}, {0, 1, 0}},
      {"l_ankle_roll", {0, 0.11295, -1.045379}, {-1, 0, 0}},  // sheet (1,0,0), flipped
      {"l_ankle_pitch", {0, 0.11295, -1.065379}, {0, 1, 0}},
      {"waist_yaw", {0, 0, 0}, {0, 0, 1}},
      {"r_shoulder_pitch", {0, -0.259056, 0.355225}, {0, -s, 0.5}},
      {"r_shoulder_roll", {0.05395, -0.259056, 0.355225}, {-1, 0, 0}},
      {"r_shoulder_yaw", {0.05395, -0.259056, 0.355225}, {0, 0, -1}},
      {"r_elbow", {0.08395, -0.259056, 0.042325}, {0, -1, 0}},
      {"r_wrist_yaw", {0.05395, -0.247556, -0.263575}, {0, 0, -1}},
      {"r_wrist_roll", {0.06795, -0.247556, -0.319575}, {-1, 0, 0}},
      {"l_shoulder_pitch", {0, 0.259056, 0.355225}, {0, -s, -0.5}},
      {"l_shoulder_roll", {0.05395, 0.259056, 0.355225}, {1, 0, 0}},
      {"l_shoulder_yaw", {0.05395, 0.259056, 0.355225}, {0, 0, 1}},
      {"l_elbow", {0.08395, 0.259056, 0.042425}, {0, -1, 0}},
      {"l_wrist_yaw", {0.05395, 0.247556, -0.263375}, {0, 0, 1}},
      {"l_wrist_roll", {0.06795, 0.247556, -0.319375}, {1, 0, 0}},
      {"neck_yaw", {0.0548813, 0, 0.350559}, {0, 0, 1}},
      {"neck_pitch", {0.0198813, 0, 0.400559}, {0, 1, 0}},
  };
  for (const Row& r : rows) {
    const JointAtZero j = jointAtZero(*model, r.name);
    EXPECT_LT((j.position - Eigen::Vector3d(r.pos[0], r.pos[1], r.pos[2])).norm(), 2e-6) << r.name;
    EXPECT_LT((j.axis - Eigen::Vector3d(r.axis[0], r.axis[1], r.axis[2])).norm(), 1e-6) << r.name;
  }
}

TEST(robot_urdf_facts, LeftRightPairsAreMirrorConsistent) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const std::string& rname : kJointOrder) {
    if (rname.rfind("r_", 0) != 0) continue;
    const std::string lname = "l_" + rname.substr(2);
    SCOPED_TRACE(rname + " / " + lname);
    const JointAtZero r = jointAtZero(*model, rname);
    const JointAtZero l = jointAtZero(*model, lname);
    EXPECT_LT((l.axis - mirrorAxis(r.axis)).norm(), 1e-6);
    // The sheet's arms differ by 1e-4 m per segment (0.3129 vs 0.3128, 0.3059 vs 0.3058).
    EXPECT_LT((l.position - mirror(r.position)).norm(), 3e-4);
    auto rl = model->getJoint(rname)->limits;
    auto ll = model->getJoint(lname)->limits;
    EXPECT_DOUBLE_EQ(rl->lower, ll->lower);
    EXPECT_DOUBLE_EQ(rl->upper, ll->upper);
    EXPECT_DOUBLE_EQ(rl->effort, ll->effort);
    EXPECT_DOUBLE_EQ(rl->velocity, ll->velocity);
  }
  // Hip roll: +q is adduction on both legs (the foot moves toward the midline).
  for (const char* hip : {"r_hip_roll", "l_hip_roll"}) {
    const JointAtZero h = jointAtZero(*model, hip);
    const Eigen::Vector3d foot = linkPoseAtZero(*model, hip[0] == 'r' ? "r_foot" : "l_foot").translation();
    const Eigen::Vector3d moved = h.position + Eigen::AngleAxisd(0.1, h.axis) * (foot - h.position);
    EXPECT_LT(std::abs(moved.y()), std::abs(foot.y())) << hip;
  }
}

TEST(robot_urdf_facts, SoleFramesAreOneDecimetreBelowTheFootFrames) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const std::string side : {"r", "l"}) {
    const Eigen::Isometry3d foot = linkPoseAtZero(*model, side + "_foot");
    const Eigen::Isometry3d sole = linkPoseAtZero(*model, side + "_sole");
    const Eigen::Vector3d d = foot.inverse() * sole.translation();
    EXPECT_NEAR(d.z(), -0.100, 0.005) << side;
    EXPECT_NEAR(d.x(), 0.04, 1e-9) << side;  // sheet §3.2: footprint centred 0.04 ahead of the ankle
    EXPECT_NEAR(d.y(), 0.0, 1e-9) << side;
    EXPECT_TRUE(sole.linear().isIdentity(1e-9)) << side << ": sole frame must be x forward, z up at q = 0";

    // The sole box: about 0.19 x 0.10, its bottom face contains the sole frame origin.
    auto l = model->getLink(side + "_foot");
    ASSERT_EQ(l->collision_array.size(), 1u);
    const auto& c = *l->collision_array[0];
    ASSERT_EQ(c.geometry->type, urdf::Geometry::BOX);
    const auto& box = static_cast<const urdf::Box&>(*c.geometry);
    EXPECT_NEAR(box.dim.x, 0.19, 0.01);
    EXPECT_NEAR(box.dim.y, 0.10, 0.01);
    EXPECT_NEAR(c.origin.position.z - box.dim.z / 2.0, d.z(), 1e-9);
    EXPECT_NEAR(c.origin.position.x, d.x(), 1e-9);
  }
  // Both soles lie in one horizontal plane, 0.11295 m either side of the middle.
  const Eigen::Vector3d r = linkPoseAtZero(*model, "r_sole").translation();
  const Eigen::Vector3d l = linkPoseAtZero(*model, "l_sole").translation();
  EXPECT_NEAR(r.z(), l.z(), 1e-9);
  EXPECT_NEAR(r.y(), -0.11295, 1e-9);
  EXPECT_NEAR(l.y(), 0.11295, 1e-9);
  // Sheet §3.2: pelvis origin about 1.165 m above the soles.
  EXPECT_NEAR(-r.z(), 1.165379, 1e-5);
}

TEST(robot_urdf_facts, HandContactsAreSphereCentresAndMirrored) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  const Eigen::Isometry3d r = linkPoseAtZero(*model, "r_hand_contact");
  const Eigen::Isometry3d l = linkPoseAtZero(*model, "l_hand_contact");
  EXPECT_LT((l.translation() - mirror(r.translation())).norm(), 5e-4);
  // Hands hang below the wrist flanges (sheet §3.2: flange at pelvis z -0.3196).
  EXPECT_LT(r.translation().z(), -0.3196 - 0.05);
  EXPECT_TRUE(r.linear().isIdentity(1e-9));
  EXPECT_TRUE(l.linear().isIdentity(1e-9));
  for (const std::string side : {"r", "l"}) {
    auto hand = model->getLink(side + "_hand");
    ASSERT_EQ(hand->collision_array.size(), 1u);
    const auto& c = *hand->collision_array[0];
    ASSERT_EQ(c.geometry->type, urdf::Geometry::SPHERE);
    const Eigen::Isometry3d centre = linkPoseAtZero(*model, side + "_hand") * toIso(c.origin);
    const Eigen::Vector3d contact = (side == "r" ? r : l).translation();
    EXPECT_LT((centre.translation() - contact).norm(), 1e-9) << side;
    EXPECT_NEAR(hand->inertial->mass, 1.75547018, 1e-8) << side;
  }
}

TEST(robot_urdf_facts, BodyPartsHaveCoarseCollisionShapes) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const char* name :
       {"pelvis", "torso", "head", "r_thigh", "l_thigh", "r_shank", "l_shank", "r_upper_arm", "l_upper_arm",
        "r_forearm", "l_forearm", "r_foot", "l_foot", "r_hand", "l_hand"}) {
    auto l = model->getLink(name);
    ASSERT_NE(l, nullptr) << name;
    ASSERT_FALSE(l->collision_array.empty()) << name;
    for (const auto& c : l->collision_array) EXPECT_NE(c->geometry->type, urdf::Geometry::MESH) << name;
  }
}

TEST(robot_urdf_facts, ThighCentreOfMassLiesWithinTheSegment) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  for (const char* thigh : {"r_thigh", "l_thigh"}) {
    const double z = model->getLink(thigh)->inertial->origin.position.z;
    // Between the hip pitch/yaw point (z = 0) and the knee (z = -0.3999) of the thigh frame.
    EXPECT_LT(z, -0.05) << thigh;
    EXPECT_GT(z, -0.35) << thigh;
  }
}

// Whole-body CoM at q = 0, predicted from the sheet (§3.1: 75.68905964 kg at pelvis-frame
// (-0.00966, -0.00167, -0.13949)) plus the two changes that move mass: the thigh CoM moved from z +0.04757
// to -0.19995 (2 x 2.62745 kg) and the two 1.75547018 kg hands 0.07 m below the flanges
// (flange z -0.319575 right, -0.319375 left; x 0.06795).
TEST(robot_urdf_facts, ZeroPoseCentreOfMassFollowsFromTheSheet) {
  auto model = loadModel();
  ASSERT_NE(model, nullptr);
  std::vector<urdf::LinkSharedPtr> links;
  model->getLinks(links);
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  double m = 0.0;
  for (const auto& l : links) {
    if (!l->inertial) continue;
    const Eigen::Vector3d c = linkPoseAtZero(*model, l->name) * toIso(l->inertial->origin).translation();
    mc += l->inertial->mass * c;
    m += l->inertial->mass;
  }
  const Eigen::Vector3d com = mc / m;
  const double m_sheet = 75.68905964, m_thighs = 2 * 2.62745, m_hand = 1.75547018;
  const Eigen::Vector3d expected = (m_sheet * Eigen::Vector3d(-0.00966, -0.00167, -0.13949) +
                                    m_thighs * Eigen::Vector3d(0, 0, -0.19995 - 0.04757) +
                                    m_hand * Eigen::Vector3d(0.06795, -0.247556, -0.319575 - 0.07) +
                                    m_hand * Eigen::Vector3d(0.06795, 0.247556, -0.319375 - 0.07)) /
                                   (m_sheet + 2 * m_hand);
  EXPECT_LT((com - expected).norm(), 2e-4)
      << "CoM " << com.transpose() << " expected " << expected.transpose();
  const double sole_z = linkPoseAtZero(*model, "r_sole").translation().z();
  RecordProperty("com_height_above_soles_at_q0", std::to_string(com.z() - sole_z));
  std::printf("q = 0: CoM in pelvis frame (%.5f, %.5f, %.5f), %.4f m above the soles\n", com.x(), com.y(),
              com.z(), com.z() - sole_z);
}
