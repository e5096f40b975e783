// Data construction and configuration-space helpers (quaternion base).
#include <algorithm>
#include <cassert>
#include <cmath>

#include "toro/model/model.hpp"

namespace toro::model {
namespace {

Eigen::Quaterniond quaternionExp(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  if (theta < 1e-8) {
    // Second-order series: exact to machine precision for such small angles.
    return Eigen::Quaterniond(1.0 - theta * theta / 8.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z())
        .normalized();
  }
  const double s = std::sin(0.5 * theta) / theta;
  return Eigen::Quaterniond(std::cos(0.5 * theta), s * phi.x(), s * phi.y(), s * phi.z());
}

Eigen::Vector3d quaternionLog(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  const double theta = 2.0 * std::atan2(s, q.w());
  return q.vec() * (theta / s);
}

}  // namespace

Data::Data(const Model& model) {
  const auto nb = static_cast<size_t>(model.nbodies);
  const Eigen::Index nv = model.nv;
  body_pose.assign(nb, Eigen::Isometry3d::Identity());
  frame_pose.assign(model.frames.size(), Eigen::Isometry3d::Identity());
  q = Eigen::VectorXd::Zero(model.nq);
  v = Eigen::VectorXd::Zero(nv);
  body_velocity.assign(nb, Vector6d::Zero());
  body_bias_acceleration.assign(nb, Vector6d::Zero());
  joint_axis_world.assign(nb, Eigen::Vector3d::Zero());
  M = Eigen::MatrixXd::Zero(nv, nv);
  C = Eigen::MatrixXd::Zero(nv, nv);
  h = Eigen::VectorXd::Zero(nv);
  g = Eigen::VectorXd::Zero(nv);
  tau = Eigen::VectorXd::Zero(nv);
  ddq = Eigen::VectorXd::Zero(nv);
  Jcom = Matrix3Xd::Zero(3, nv);
  Ag = Matrix6Xd::Zero(6, nv);
  T = Eigen::MatrixXd::Identity(nv, nv);
  Tinv = Eigen::MatrixXd::Identity(nv, nv);
  Mc = Eigen::MatrixXd::Zero(nv, nv);
  Cc = Eigen::MatrixXd::Zero(nv, nv);
  gc = Eigen::VectorXd::Zero(nv);
  hc = Eigen::VectorXd::Zero(nv);
  body_inertia_world.assign(nb, Matrix6d::Zero());
  composite_inertia.assign(nb, Matrix6d::Zero());
  composite_bias.assign(nb, Matrix6d::Zero());
  body_acceleration.assign(nb, Vector6d::Zero());
  body_force.assign(nb, Vector6d::Zero());
  S = Matrix6Xd::Zero(6, nv);
  Sdot = Matrix6Xd::Zero(6, nv);
  subtree_mass.assign(nb, 0.0);
  subtree_mass_com.assign(nb, Eigen::Vector3d::Zero());
  work_nv_nv = Eigen::MatrixXd::Zero(nv, nv);
  work_nv = Eigen::VectorXd::Zero(nv);
  work_nv2 = Eigen::VectorXd::Zero(nv);
  dJcom = Matrix3Xd::Zero(3, nv);
  llt = Eigen::LLT<Eigen::MatrixXd>(nv);
  llt.compute(Eigen::MatrixXd::Identity(nv, nv));
}

Eigen::VectorXd neutral(const Model& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
  if (model.base_type == BaseType::kFloating) q(6) = 1.0;
  for (int j = 0; j < model.njoints; ++j) {
    q(model.jointIdxQ(j)) = std::clamp(0.0, model.lower_position_limit(j), model.upper_position_limit(j));
  }
  return q;
}

void integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, double dt, Eigen::Ref<Eigen::VectorXd> q_out) {
  assert(q.size() == model.nq && v.size() == model.nv && q_out.size() == model.nq);
  const int bv = model.baseNv();
  if (model.base_type == BaseType::kFloating) {
    const Eigen::Quaterniond quat(q(6), q(3), q(4), q(5));
    const Eigen::Quaterniond next = (quaternionExp(dt * v.segment<3>(3)) * quat).normalized();
    q_out.head<3>() = q.head<3>() + dt * v.head<3>();
    q_out(3) = next.x();
    q_out(4) = next.y();
    q_out(5) = next.z();
    q_out(6) = next.w();
  }
  q_out.tail(model.njoints) = q.tail(model.njoints) + dt * v.segment(bv, model.njoints);
}

void difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                const Eigen::Ref<const Eigen::VectorXd>& q1, Eigen::Ref<Eigen::VectorXd> v_out) {
  assert(q0.size() == model.nq && q1.size() == model.nq && v_out.size() == model.nv);
  if (model.base_type == BaseType::kFloating) {
    const Eigen::Quaterniond a(q0(6), q0(3), q0(4), q0(5));
    const Eigen::Quaterniond b(q1(6), q1(3), q1(4), q1(5));
    v_out.head<3>() = q1.head<3>() - q0.head<3>();
    v_out.segment<3>(3) = quaternionLog(b.normalized() * a.normalized().conjugate());
  }
  v_out.tail(model.njoints) = q1.tail(model.njoints) - q0.tail(model.njoints);
}

std::string describeInvalidState(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (q.size() != model.nq)
    return "q has size " + std::to_string(q.size()) + ", model '" + model.name +
           "' needs nq = " + std::to_string(model.nq);
  if (v.size() != model.nv)
    return "v has size " + std::to_string(v.size()) + ", model '" + model.name +
           "' needs nv = " + std::to_string(model.nv);
  static const char* kBaseQ[] = {
      "base x",           "base y", "base z", "base quaternion x", "base quaternion y", "base quaternion z",
      "base quaternion w"};
  static const char* kBaseV[] = {"base linear velocity x",  "base linear velocity y",
                                 "base linear velocity z",  "base angular velocity x",
                                 "base angular velocity y", "base angular velocity z"};
  // The first non-finite entry of x ("q" or "v"), named by its base coordinate or its joint.
  auto nonFinite = [&](const Eigen::Ref<const Eigen::VectorXd>& x, const char* symbol,
                       const char* const* base_names, Eigen::Index base_size) -> std::string {
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      if (std::isfinite(x(i))) continue;
      const std::string what = i < base_size
                                   ? std::string(base_names[i])
                                   : "joint '" + model.joint_names[static_cast<size_t>(i - base_size)] + "'";
      return std::string(symbol) + "[" + std::to_string(i) + "] (" + what + ") is not finite";
    }
    return {};
  };
  if (std::string e = nonFinite(q, "q", kBaseQ, model.baseNq()); !e.empty()) return e;
  if (std::string e = nonFinite(v, "v", kBaseV, model.baseNv()); !e.empty()) return e;
  if (model.base_type == BaseType::kFloating && std::abs(q.segment<4>(3).norm() - 1.0) > 1e-6) {
    return "base quaternion q[3:7] has norm " + std::to_string(q.segment<4>(3).norm()) + ", expected 1";
  }
  return {};
}

void normalizeConfiguration(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  if (model.base_type == BaseType::kFloating) q.segment<4>(3).normalize();
}

}  // namespace toro::model
