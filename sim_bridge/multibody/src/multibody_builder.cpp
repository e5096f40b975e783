#include "toro/sim/multibody_builder.hpp"

#include <Eigen/Eigenvalues>
#include <cassert>

namespace toro::sim {
namespace {

using toro::model::BaseType;
using toro::model::JointType;
using toro::model::Model;

btVector3 bt(const Eigen::Vector3d& v) {
  return btVector3(v.x(), v.y(), v.z());
}
Eigen::Vector3d eig(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}
btQuaternion btQuat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
Eigen::Matrix3d eigRot(const btQuaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
}

// World pose of Bullet's base frame (root CoM, principal axes) and the root origin pose.
struct BasePose {
  Eigen::Matrix3d R_root;
  Eigen::Vector3d p_root;
};
BasePose rootPose(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q) {
  BasePose b{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  if (model.base_type == BaseType::kFloating) {
    b.R_root = Eigen::Quaterniond(q(6), q(3), q(4), q(5)).normalized().toRotationMatrix();
    b.p_root = q.head<3>();
  }
  return b;
}

}  // namespace

MultiBodyRobot buildMultiBody(const Model& model, const MultiBodyOptions& options) {
  MultiBodyRobot robot;
  MultiBodyMapping& map = robot.mapping;
  const auto nb = static_cast<size_t>(model.nbodies);
  map.link_of_body.resize(nb);
  map.com_frame_in_body.resize(nb);
  map.principal_inertia.resize(nb);
  for (size_t b = 0; b < nb; ++b) {
    map.link_of_body[b] = static_cast<int>(b) - 1;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(model.body_inertia[b]);
    Eigen::Matrix3d P = es.eigenvectors();
    if (P.determinant() < 0.0) P.col(2) = -P.col(2);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = P;
    X.translation() = model.body_com[b];
    map.com_frame_in_body[b] = X;
    map.principal_inertia[b] = es.eigenvalues();
  }
  robot.body = std::make_unique<btMultiBody>(model.njoints, model.body_mass[0], bt(map.principal_inertia[0]),
                                             model.base_type == BaseType::kFixed, /*canSleep=*/false);
  btMultiBody& mb = *robot.body;
  for (int b = 1; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const auto p = static_cast<size_t>(model.parent[k]);
    const Eigen::Isometry3d& Xj = model.joint_placement[k];  // body frame in parent body frame at q = 0
    const Eigen::Matrix3d& Pp = map.com_frame_in_body[p].linear();
    const Eigen::Matrix3d& Pb = map.com_frame_in_body[k].linear();
    // Bullet's rotParentToThis maps parent-link-frame coordinates to this-link-frame coordinates.
    const Eigen::Matrix3d rot_parent_to_this = Pb.transpose() * Xj.linear().transpose() * Pp;
    const Eigen::Vector3d parent_com_to_pivot = Pp.transpose() * (Xj.translation() - model.body_com[p]);
    const Eigen::Vector3d pivot_to_com = Pb.transpose() * model.body_com[k];
    const Eigen::Vector3d axis = Pb.transpose() * model.joint_axis[k];
    if (model.joint_type[k] == JointType::kRevolute) {
      mb.setupRevolute(b - 1, model.body_mass[k], bt(map.principal_inertia[k]), map.link_of_body[p],
                       btQuat(rot_parent_to_this), bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
    } else {
      mb.setupPrismatic(b - 1, model.body_mass[k], bt(map.principal_inertia[k]), map.link_of_body[p],
                        btQuat(rot_parent_to_this), bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com),
                        true);
    }
  }
  mb.finalizeMultiDof();
  mb.setLinearDamping(0.0);
  mb.setAngularDamping(0.0);
  mb.setCanSleep(false);
  mb.setUseGyroTerm(options.use_gyro_term);
  mb.setMaxCoordinateVelocity(options.max_coordinate_velocity);
  return robot;
}

void setMultiBodyState(const Model& model, const MultiBodyRobot& robot,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v) {
  assert(q.size() == model.nq && v.size() == model.nv);
  btMultiBody& mb = *robot.body;
  const BasePose root = rootPose(model, q);
  const Eigen::Isometry3d& L0 = robot.mapping.com_frame_in_body[0];
  const Eigen::Matrix3d R_link = root.R_root * L0.linear();
  const Eigen::Vector3d r = root.R_root * L0.translation();  // root origin -> root CoM, world
  mb.setBasePos(bt(root.p_root + r));
  mb.setWorldToBaseRot(btQuat(R_link.transpose()));
  if (model.base_type == BaseType::kFloating) {
    const Eigen::Vector3d w = v.segment<3>(3);
    mb.setBaseOmega(bt(w));
    mb.setBaseVel(bt(v.head<3>() + w.cross(r)));
  } else {
    mb.setBaseOmega(btVector3(0, 0, 0));
    mb.setBaseVel(btVector3(0, 0, 0));
  }
  for (int j = 0; j < model.njoints; ++j) {
    mb.setJointPos(j, q(model.jointIdxQ(j)));
    mb.setJointVel(j, v(model.jointIdxV(j)));
  }
}

void getMultiBodyState(const Model& model, const MultiBodyRobot& robot, Eigen::Ref<Eigen::VectorXd> q,
                       Eigen::Ref<Eigen::VectorXd> v) {
  assert(q.size() == model.nq && v.size() == model.nv);
  const btMultiBody& mb = *robot.body;
  if (model.base_type == BaseType::kFloating) {
    const Eigen::Isometry3d& L0 = robot.mapping.com_frame_in_body[0];
    const Eigen::Matrix3d R_link = eigRot(mb.getWorldToBaseRot()).transpose();
    const Eigen::Matrix3d R_root = R_link * L0.linear().transpose();
    const Eigen::Vector3d r = R_root * L0.translation();
    const Eigen::Quaterniond quat(R_root);
    q.head<3>() = eig(mb.getBasePos()) - r;
    q(3) = quat.x();
    q(4) = quat.y();
    q(5) = quat.z();
    q(6) = quat.w();
    const Eigen::Vector3d w = eig(mb.getBaseOmega());
    v.head<3>() = eig(mb.getBaseVel()) - w.cross(r);
    v.segment<3>(3) = w;
  }
  for (int j = 0; j < model.njoints; ++j) {
    q(model.jointIdxQ(j)) = mb.getJointPos(j);
    v(model.jointIdxV(j)) = mb.getJointVel(j);
  }
}

void applyGeneralizedForces(const Model& model, const MultiBodyRobot& robot,
                            const Eigen::Ref<const Eigen::VectorXd>& tau, bool with_gravity) {
  assert(tau.size() == model.nv);
  btMultiBody& mb = *robot.body;
  mb.clearForcesAndTorques();
  if (model.base_type == BaseType::kFloating) {
    // Our base torque is about the root origin; Bullet applies base wrenches at the root CoM.
    const Eigen::Matrix3d R_link = eigRot(mb.getWorldToBaseRot()).transpose();
    const Eigen::Vector3d r = R_link * robot.mapping.com_frame_in_body[0].linear().transpose() *
                              robot.mapping.com_frame_in_body[0].translation();
    const Eigen::Vector3d f = tau.head<3>();
    mb.addBaseForce(bt(f));
    mb.addBaseTorque(bt(tau.segment<3>(3) - r.cross(f)));
  }
  if (with_gravity) {
    mb.addBaseForce(bt(model.body_mass[0] * model.gravity));
    for (int b = 1; b < model.nbodies; ++b) {
      mb.addLinkForce(b - 1, bt(model.body_mass[static_cast<size_t>(b)] * model.gravity));
    }
  }
  for (int j = 0; j < model.njoints; ++j) mb.addJointTorque(j, tau(model.jointIdxV(j)));
}

void computeBulletAccelerations(const Model& model, const MultiBodyRobot& robot, AbaScratch& scratch,
                                Eigen::Ref<Eigen::VectorXd> vdot) {
  assert(vdot.size() == model.nv);
  btMultiBody& mb = *robot.body;
  const int n = 6 + mb.getNumDofs();
  Eigen::VectorXd before(n), after(n);
  for (int i = 0; i < n; ++i) before(i) = mb.getVelocityVector()[i];
  // With dt = 1 Bullet adds exactly its accelerations to the velocities (no clamping: see options).
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(1.0, scratch.r, scratch.v, scratch.m, false, false,
                                                          false);
  for (int i = 0; i < n; ++i) after(i) = mb.getVelocityVector()[i];
  const Eigen::VectorXd acc = after - before;
  // Restore the velocities.
  mb.setBaseOmega(btVector3(before(0), before(1), before(2)));
  mb.setBaseVel(btVector3(before(3), before(4), before(5)));
  for (int j = 0; j < model.njoints; ++j) mb.setJointVel(j, before(6 + j));

  if (model.base_type == BaseType::kFloating) {
    // Bullet: (ω̇, classical acceleration of the root CoM), world. Ours: (p̈ of the root origin, ω̇).
    const Eigen::Matrix3d R_link = eigRot(mb.getWorldToBaseRot()).transpose();
    const Eigen::Vector3d r = R_link * robot.mapping.com_frame_in_body[0].linear().transpose() *
                              robot.mapping.com_frame_in_body[0].translation();
    const Eigen::Vector3d w = before.head<3>();
    const Eigen::Vector3d wd = acc.head<3>();
    vdot.head<3>() = acc.segment<3>(3) - wd.cross(r) - w.cross(w.cross(r));
    vdot.segment<3>(3) = wd;
  }
  for (int j = 0; j < model.njoints; ++j) vdot(model.jointIdxV(j)) = acc(6 + j);
}

}  // namespace toro::sim
