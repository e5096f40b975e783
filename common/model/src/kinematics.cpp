// Forward kinematics, frame Jacobians and CoM quantities (world Plücker coordinates internally).
#include <cassert>

#include "spatial.hpp"

namespace toro::model {
using detail::motionAt;

namespace {

// Poses, world spatial inertias, joint axes and motion-subspace columns S (6 x nv).
void kinematicsPositions(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  assert(q.size() == model.nq);
  data.q = q;
  Eigen::Isometry3d& base = data.body_pose[0];
  if (model.base_type == BaseType::kFloating) {
    base.linear() = Eigen::Quaterniond(q(6), q(3), q(4), q(5)).normalized().toRotationMatrix();
    base.translation() = q.head<3>();
    data.S.leftCols<6>().setZero();
    data.S.topLeftCorner<3, 3>().setIdentity();
    data.S.block<3, 3>(0, 3) = detail::skew(base.translation());
    data.S.block<3, 3>(3, 3).setIdentity();
  } else {
    base.setIdentity();
  }
  const int bq = model.baseNq(), bv = model.baseNv();
  for (int b = 0; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    if (b > 0) {
      const double qj = q(bq + b - 1);
      Eigen::Isometry3d X = model.joint_placement[k];
      const Eigen::Vector3d& axis = model.joint_axis[k];
      if (model.joint_type[k] == JointType::kRevolute) {
        X.linear() = X.linear() * Eigen::AngleAxisd(qj, axis).toRotationMatrix();
      } else {
        X.translation() += X.linear() * (axis * qj);
      }
      const Eigen::Isometry3d& P = data.body_pose[static_cast<size_t>(model.parent[k])];
      Eigen::Isometry3d& B = data.body_pose[k];
      B.linear().noalias() = P.linear() * X.linear();
      B.translation().noalias() = P.linear() * X.translation();
      B.translation() += P.translation();
      const Eigen::Vector3d a = B.linear() * axis;
      data.joint_axis_world[k] = a;
      auto s = data.S.col(bv + b - 1);
      if (model.joint_type[k] == JointType::kRevolute) {
        s.head<3>() = B.translation().cross(a);
        s.tail<3>() = a;
      } else {
        s.head<3>() = a;
        s.tail<3>().setZero();
      }
    }
    const Eigen::Isometry3d& B = data.body_pose[k];
    const Eigen::Vector3d c = B.translation() + B.linear() * model.body_com[k];
    const Eigen::Matrix3d Ic = B.linear() * model.body_inertia[k] * B.linear().transpose();
    detail::spatialInertia(model.body_mass[k], c, Ic, data.body_inertia_world[k]);
  }
  for (size_t f = 0; f < model.frames.size(); ++f) {
    const Frame& fr = model.frames[f];
    data.frame_pose[f] = data.body_pose[static_cast<size_t>(fr.body)] * fr.placement;
  }
}

}  // namespace

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  kinematicsPositions(model, data, q);
  for (auto& v : data.body_velocity) v.setZero();
  for (auto& a : data.body_bias_acceleration) a.setZero();
  data.Sdot.setZero();
  data.v.setZero();
  data.has_velocity = false;
}

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v) {
  assert(v.size() == model.nv);
  kinematicsPositions(model, data, q);
  data.v = v;
  const int bv = model.baseNv();
  if (model.base_type == BaseType::kFloating) {
    // Base spatial velocity (ṗ - ω × p, ω); its derivative at p̈ = ω̇ = 0 is (-ω × ṗ, 0).
    const Eigen::Vector3d p = data.body_pose[0].translation();
    const Eigen::Vector3d pd = v.head<3>();
    const Eigen::Vector3d w = v.segment<3>(3);
    data.body_velocity[0].head<3>() = pd - w.cross(p);
    data.body_velocity[0].tail<3>() = w;
    data.body_bias_acceleration[0].head<3>() = -w.cross(pd);
    data.body_bias_acceleration[0].tail<3>().setZero();
    data.Sdot.leftCols<6>().setZero();
    data.Sdot.block<3, 3>(0, 3) = detail::skew(pd);
  } else {
    data.body_velocity[0].setZero();
    data.body_bias_acceleration[0].setZero();
  }
  for (int b = 1; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const auto p = static_cast<size_t>(model.parent[k]);
    const Vector6d s = data.S.col(bv + b - 1);
    const double qd = v(bv + b - 1);
    data.body_velocity[k] = data.body_velocity[p] + s * qd;
    const Vector6d sdot = detail::crossMotion(data.body_velocity[k], s);
    data.Sdot.col(bv + b - 1) = sdot;
    data.body_bias_acceleration[k] = data.body_bias_acceleration[p] + sdot * qd;
  }
  data.has_velocity = true;
}

Vector6d frameVelocity(const Model& model, const Data& data, int frame) {
  const auto f = static_cast<size_t>(frame);
  const auto b = static_cast<size_t>(model.frames[f].body);
  return motionAt(data.body_velocity[b], data.frame_pose[f].translation());
}

void frameJacobian(const Model& model, const Data& data, int frame, Eigen::Ref<Eigen::MatrixXd> J) {
  assert(J.rows() == 6 && J.cols() == model.nv);
  const auto f = static_cast<size_t>(frame);
  const Eigen::Vector3d x = data.frame_pose[f].translation();
  J.setZero();
  const int bv = model.baseNv();
  for (int b = model.frames[f].body; b > 0; b = model.parent[static_cast<size_t>(b)]) {
    const int col = bv + b - 1;
    const auto s = data.S.col(col);
    J.col(col).head<3>() = s.head<3>() + s.tail<3>().cross(x);
    J.col(col).tail<3>() = s.tail<3>();
  }
  if (model.base_type == BaseType::kFloating) {
    J.topLeftCorner<3, 3>().setIdentity();
    J.block<3, 3>(0, 3) = -detail::skew(x - data.body_pose[0].translation());
    J.block<3, 3>(3, 3).setIdentity();
  }
}

Vector6d frameClassicalAccelerationBias(const Model& model, const Data& data, int frame) {
  const auto f = static_cast<size_t>(frame);
  const auto b = static_cast<size_t>(model.frames[f].body);
  const Eigen::Vector3d x = data.frame_pose[f].translation();
  const Vector6d& a = data.body_bias_acceleration[b];
  const Vector6d& v = data.body_velocity[b];
  Vector6d r;
  const Eigen::Vector3d w = v.tail<3>();
  const Eigen::Vector3d vx = v.head<3>() + w.cross(x);
  r.head<3>() = a.head<3>() + a.tail<3>().cross(x) + w.cross(vx);
  r.tail<3>() = a.tail<3>();
  return r;
}

const Eigen::Vector3d& centerOfMass(const Model& model, Data& data) {
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int b = 0; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const Matrix6d& I = data.body_inertia_world[k];
    // I(3:6, 0:3) = m [c]×: read m c back from it.
    mc += Eigen::Vector3d(I(5, 1), I(3, 2), I(4, 0));
    p += (I * data.body_velocity[k]).head<3>();
  }
  data.com = mc / model.total_mass;
  data.com_velocity = p / model.total_mass;  // zero when FK had no velocity
  return data.com;
}

void centerOfMassJacobian(const Model& model, Data& data) {
  for (int b = model.nbodies - 1; b >= 0; --b) {
    const auto k = static_cast<size_t>(b);
    const Matrix6d& I = data.body_inertia_world[k];
    data.subtree_mass[k] = model.body_mass[k];
    data.subtree_mass_com[k] = Eigen::Vector3d(I(5, 1), I(3, 2), I(4, 0));
  }
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    const auto p = static_cast<size_t>(model.parent[k]);
    data.subtree_mass[p] += data.subtree_mass[k];
    data.subtree_mass_com[p] += data.subtree_mass_com[k];
  }
  const double inv_m = 1.0 / model.total_mass;
  data.com = data.subtree_mass_com[0] * inv_m;
  const int bv = model.baseNv();
  for (int b = 1; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const auto s = data.S.col(bv + b - 1);
    // Σ_i m_i (S_lin + S_ang × c_i) over the subtree of b.
    data.Jcom.col(bv + b - 1) =
        inv_m * (data.subtree_mass[k] * s.head<3>() + s.tail<3>().cross(data.subtree_mass_com[k]));
  }
  if (model.base_type == BaseType::kFloating) {
    data.Jcom.leftCols<3>().setIdentity();
    data.Jcom.middleCols<3>(3) = -detail::skew(data.com - data.body_pose[0].translation());
  }
}

}  // namespace toro::model
