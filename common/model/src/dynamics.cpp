// CRBA, RNEA, Coriolis matrix and forward dynamics, in world Plücker coordinates.
#include <cassert>

#include "spatial.hpp"

namespace toro::model {
namespace {

// Recursive Newton-Euler: body accelerations from the base acceleration `a0` and joint accelerations
// (nullptr = 0), forces f_b = I a + v ×* I v accumulated toward the root; generalized forces in `out`.
// The spatial gravity trick (a0 -= (g, 0)) is applied by the callers through `a0`.
void rneaPass(const Model& model, Data& data, const Vector6d& a0, const double* qdd, bool use_velocity,
              Eigen::VectorXd& out) {
  const int bv = model.baseNv();
  data.body_acceleration[0] = a0;
  {
    const Matrix6d& I = data.body_inertia_world[0];
    data.body_force[0].noalias() = I * a0;
    if (use_velocity) {
      const Vector6d& v = data.body_velocity[0];
      data.body_force[0] += detail::crossForce(v, I * v);
    }
  }
  for (int b = 1; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const auto p = static_cast<size_t>(model.parent[k]);
    const int col = bv + b - 1;
    Vector6d a = data.body_acceleration[p];
    if (qdd != nullptr) a += data.S.col(col) * qdd[col];
    if (use_velocity) a += data.body_bias_acceleration[k] - data.body_bias_acceleration[p];
    data.body_acceleration[k] = a;
    const Matrix6d& I = data.body_inertia_world[k];
    if (use_velocity) {
      const Vector6d& v = data.body_velocity[k];
      data.body_force[k].noalias() = I * a;
      data.body_force[k] += detail::crossForce(v, I * v);
    } else {
      data.body_force[k].noalias() = I * a;
    }
  }
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    const int col = bv + b - 1;
    out(col) = data.S.col(col).dot(data.body_force[k]);
    data.body_force[static_cast<size_t>(model.parent[k])] += data.body_force[k];
  }
  if (model.base_type == BaseType::kFloating) {
    // τ_base = S_baseᵀ f_0 = (force, torque about the base origin), world axes.
    out.head<6>() = detail::forceAbout(data.body_force[0], data.body_pose[0].translation());
  }
}

// Base spatial acceleration for base v̇ (p̈, ω̇) (floating) plus the gravity trick.
Vector6d baseAcceleration(const Model& model, const Data& data, const double* a_base) {
  Vector6d a0 = Vector6d::Zero();
  if (model.base_type == BaseType::kFloating) {
    a0 = data.body_bias_acceleration[0];  // Ṡ_base v_base
    if (a_base != nullptr) {
      const Eigen::Map<const Eigen::Vector3d> pdd(a_base), wd(a_base + 3);
      a0.head<3>() += pdd + data.body_pose[0].translation().cross(wd);
      a0.tail<3>() += wd;
    }
  }
  a0.head<3>() -= model.gravity;
  return a0;
}

}  // namespace

void crba(const Model& model, Data& data) {
  const int bv = model.baseNv();
  detail::compositeInertias(model, data);
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    const int col = bv + b - 1;
    const Vector6d F = data.composite_inertia[k] * data.S.col(col);
    data.M(col, col) = data.S.col(col).dot(F);
    for (int a = model.parent[k]; a > 0; a = model.parent[static_cast<size_t>(a)]) {
      const int acol = bv + a - 1;
      const double m = data.S.col(acol).dot(F);
      data.M(acol, col) = m;
      data.M(col, acol) = m;
    }
    if (model.base_type == BaseType::kFloating) {
      const Vector6d fb = detail::forceAbout(F, data.body_pose[0].translation());
      data.M.block<6, 1>(0, col) = fb;
      data.M.block<1, 6>(col, 0) = fb.transpose();
    }
  }
  if (model.base_type == BaseType::kFloating) {
    const auto Sb = data.S.leftCols<6>();
    data.M.topLeftCorner<6, 6>().noalias() = Sb.transpose() * data.composite_inertia[0] * Sb;
  }
}

const Eigen::VectorXd& rnea(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& a) {
  assert(a.size() == model.nv && data.has_velocity);
  const Vector6d a0 = baseAcceleration(model, data, a.data());
  rneaPass(model, data, a0, a.data(), true, data.tau);
  return data.tau;
}

const Eigen::VectorXd& nonLinearEffects(const Model& model, Data& data) {
  assert(data.has_velocity);
  const Vector6d a0 = baseAcceleration(model, data, nullptr);
  rneaPass(model, data, a0, nullptr, true, data.h);
  return data.h;
}

const Eigen::VectorXd& computeGeneralizedGravity(const Model& model, Data& data) {
  Vector6d a0 = Vector6d::Zero();
  a0.head<3>() = -model.gravity;
  rneaPass(model, data, a0, nullptr, false, data.g);
  return data.g;
}

void computeCoriolisMatrix(const Model& model, Data& data) {
  const int bv = model.baseNv();
  for (int b = 0; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const Matrix6d& I = data.body_inertia_world[k];
    const Vector6d& v = data.body_velocity[k];
    data.composite_inertia[k] = I;
    // Body Coriolis factor B(v) = ½ (v×* I + (I v)×̄* - I v×): B v = v×* I v and İ - 2B skew.
    data.composite_bias[k] =
        0.5 * (detail::crfMatrix(v) * I + detail::crfBarMatrix(I * v) - I * detail::crmMatrix(v));
  }
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    const auto p = static_cast<size_t>(model.parent[k]);
    const int col = bv + b - 1;
    const Matrix6d& Ic = data.composite_inertia[k];
    const Matrix6d& Bc = data.composite_bias[k];
    const auto s = data.S.col(col);
    const Vector6d F1 = Ic * data.Sdot.col(col) + Bc * s;
    const Vector6d F2 = Ic * s;
    const Vector6d F3 = Bc.transpose() * s;
    data.C(col, col) = s.dot(F1);
    for (int a = model.parent[k]; a > 0; a = model.parent[static_cast<size_t>(a)]) {
      const int acol = bv + a - 1;
      data.C(acol, col) = data.S.col(acol).dot(F1);
      data.C(col, acol) = data.Sdot.col(acol).dot(F2) + data.S.col(acol).dot(F3);
    }
    if (model.base_type == BaseType::kFloating) {
      const auto Sb = data.S.leftCols<6>();
      const auto Sbd = data.Sdot.leftCols<6>();
      data.C.block<6, 1>(0, col).noalias() = Sb.transpose() * F1;
      data.C.block<1, 6>(col, 0).noalias() = F2.transpose() * Sbd + F3.transpose() * Sb;
    }
    data.composite_inertia[p] += Ic;
    data.composite_bias[p] += Bc;
  }
  if (model.base_type == BaseType::kFloating) {
    const auto Sb = data.S.leftCols<6>();
    const auto Sbd = data.Sdot.leftCols<6>();
    const Matrix6d& Ic = data.composite_inertia[0];
    const Matrix6d& Bc = data.composite_bias[0];
    data.C.topLeftCorner<6, 6>().noalias() = Sb.transpose() * (Ic * Sbd + Bc * Sb);
  }
}

const Eigen::VectorXd& forwardDynamics(const Model& model, Data& data,
                                       const Eigen::Ref<const Eigen::VectorXd>& tau) {
  assert(tau.size() == model.nv);
  (void)model;
  data.llt.compute(data.M);
  data.ddq = tau - data.h;
  data.llt.solveInPlace(data.ddq);
  return data.ddq;
}

double kineticEnergy(const Model& model, const Data& data) {
  double e = 0.0;
  for (int b = 0; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    e += 0.5 * data.body_velocity[k].dot(data.body_inertia_world[k] * data.body_velocity[k]);
  }
  return e;
}

double potentialEnergy(const Model& model, const Data& data) {
  double e = 0.0;
  for (int b = 0; b < model.nbodies; ++b) {
    const Matrix6d& I = data.body_inertia_world[static_cast<size_t>(b)];
    e -= model.gravity.dot(Eigen::Vector3d(I(5, 1), I(3, 2), I(4, 0)));
  }
  return e;
}

}  // namespace toro::model
