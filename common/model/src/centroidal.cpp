// Centroidal momentum matrix, its bias, and the paper's CoM coordinates (eq. (1)).
#include <cassert>

#include "spatial.hpp"

namespace toro::model {
namespace {

Eigen::Vector3d massCom(const Matrix6d& I) {
  return Eigen::Vector3d(I(5, 1), I(3, 2), I(4, 0));
}

// X (rows x nv) <- T^-T X in place: rows 3..5 -= [r]× rows 0..2, rows 6.. -= Jqᵀ rows 0..2.
void leftMultiplyTinvT(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> X) {
  const Eigen::Vector3d r = data.com - data.body_pose[0].translation();
  const Eigen::Matrix3d rx = detail::skew(r);
  const int n = model.njoints;
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    const Eigen::Vector3d top = X.block<3, 1>(0, c);
    X.block<3, 1>(3, c) -= rx * top;
    X.col(c).tail(n).noalias() -= data.Jcom.rightCols(n).transpose() * top;
  }
}

}  // namespace

void computeCentroidalMap(const Model& model, Data& data) {
  const int bv = model.baseNv();
  detail::compositeInertias(model, data);
  data.com = massCom(data.composite_inertia[0]) / model.total_mass;
  // Column j: momentum of the subtree moved by unit q̇_j (Ic S_j), taken about the CoM.
  for (int b = 1; b < model.nbodies; ++b) {
    const int col = bv + b - 1;
    const Vector6d F = data.composite_inertia[static_cast<size_t>(b)] * data.S.col(col);
    data.Ag.col(col) = detail::forceAbout(F, data.com);
  }
  if (model.base_type == BaseType::kFloating) {
    for (int c = 0; c < 6; ++c) {
      const Vector6d F = data.composite_inertia[0] * data.S.col(c);
      data.Ag.col(c) = detail::forceAbout(F, data.com);
    }
  }
}

void computeCentroidalMapTimeVariation(const Model& model, Data& data) {
  assert(data.has_velocity);
  // ḣ about a fixed world point = Σ_b (I_b a_b + v_b ×* I_b v_b) with a_b at v̇ = 0, no gravity;
  // shifted to the CoM: k̇_G = k̇_O - c × ṗ_lin (the ċ × m ċ term vanishes).
  Vector6d hdot = Vector6d::Zero(), h = Vector6d::Zero();
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  for (int b = 0; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const Matrix6d& I = data.body_inertia_world[k];
    const Vector6d& v = data.body_velocity[k];
    const Vector6d Iv = I * v;
    hdot += I * data.body_bias_acceleration[k] + detail::crossForce(v, Iv);
    h += Iv;
    mc += massCom(I);
  }
  data.com = mc / model.total_mass;
  data.com_velocity = h.head<3>() / model.total_mass;
  data.hg = detail::forceAbout(h, data.com);
  data.dAg_v = detail::forceAbout(hdot, data.com);
}

void rightMultiplyTinv(const Model& model, const Data& data, const Eigen::Ref<const Eigen::MatrixXd>& J,
                       Eigen::Ref<Eigen::MatrixXd> J_out) {
  assert(model.base_type == BaseType::kFloating);
  assert(J.cols() == model.nv && J_out.cols() == model.nv && J.rows() == J_out.rows());
  const Eigen::Vector3d r = data.com - data.body_pose[0].translation();
  const Eigen::Matrix3d rx = detail::skew(r);
  const int n = model.njoints;
  // Columns 0..2 are read before being (not) changed, so J_out may alias J.
  for (Eigen::Index i = 0; i < J.rows(); ++i) {
    const Eigen::RowVector3d lin = J.block<1, 3>(i, 0);
    J_out.block<1, 3>(i, 3) = J.block<1, 3>(i, 3) + lin * rx;
    if (&J_out.coeffRef(i, 0) != &J.coeff(i, 0)) J_out.row(i).tail(n) = J.row(i).tail(n);
    J_out.row(i).tail(n).noalias() -= lin * data.Jcom.rightCols(n);
    J_out.block<1, 3>(i, 0) = lin;
  }
}

void computeCentroidalCoordinates(const Model& model, Data& data) {
  assert(model.base_type == BaseType::kFloating && data.has_velocity);
  const int n = model.njoints;
  const Eigen::Vector3d p = data.body_pose[0].translation();
  const Eigen::Vector3d r = data.com - p;
  const Eigen::Matrix3d rx = detail::skew(r);
  data.T.setIdentity();
  data.T.block<3, 3>(0, 3) = -rx;
  data.T.topRightCorner(3, n) = data.Jcom.rightCols(n);
  data.Tinv.setIdentity();
  data.Tinv.block<3, 3>(0, 3) = rx;
  data.Tinv.topRightCorner(3, n) = -data.Jcom.rightCols(n);

  // Ṫ (top 3 rows only): d/dt [ -[r]×, Jcom_q ]. Column of Jcom_q for joint b is
  // (m_sub S_lin + S_ang × Σ m c)/m, so its rate is (m_sub Ṡ_lin + Ṡ_ang × Σ m c + S_ang × P_sub)/m with
  // P_sub the subtree linear momentum.
  const double inv_m = 1.0 / model.total_mass;
  for (int b = model.nbodies - 1; b >= 0; --b) {
    const auto k = static_cast<size_t>(b);
    const Matrix6d& I = data.body_inertia_world[k];
    data.subtree_mass[k] = model.body_mass[k];
    data.subtree_mass_com[k] = massCom(I);
    data.body_force[k] = I * data.body_velocity[k];  // momentum (workspace)
  }
  for (int b = model.nbodies - 1; b > 0; --b) {
    const auto k = static_cast<size_t>(b);
    const auto pa = static_cast<size_t>(model.parent[k]);
    data.subtree_mass[pa] += data.subtree_mass[k];
    data.subtree_mass_com[pa] += data.subtree_mass_com[k];
    data.body_force[pa] += data.body_force[k];
  }
  const Eigen::Vector3d com_velocity = data.body_force[0].head<3>() * inv_m;
  data.dJcom.setZero();
  data.dJcom.middleCols<3>(3) = -detail::skew(com_velocity - data.body_velocity[0].head<3>() -
                                              data.body_velocity[0].tail<3>().cross(p));
  for (int b = 1; b < model.nbodies; ++b) {
    const auto k = static_cast<size_t>(b);
    const int col = 6 + b - 1;
    const auto s = data.S.col(col);
    const auto sd = data.Sdot.col(col);
    data.dJcom.col(col) =
        inv_m * (data.subtree_mass[k] * sd.head<3>() + sd.tail<3>().cross(data.subtree_mass_com[k]) +
                 s.tail<3>().cross(data.body_force[k].head<3>()));
  }

  // Mc = T^-T M T^-1.
  rightMultiplyTinv(model, data, data.M, data.work_nv_nv);  // W = M T^-1
  data.Mc = data.work_nv_nv;
  leftMultiplyTinvT(model, data, data.Mc);
  // Cc = T^-T (C - W Ṫ) T^-1, Ṫ nonzero only in its first three rows.
  data.Cc = data.C;
  data.Cc.noalias() -= data.work_nv_nv.leftCols<3>() * data.dJcom;
  rightMultiplyTinv(model, data, data.Cc, data.Cc);
  leftMultiplyTinvT(model, data, data.Cc);
  // gc = T^-T g, hc = Cc (T v) + gc.
  data.gc = data.g;
  leftMultiplyTinvT(model, data, data.gc);
  data.work_nv.noalias() = data.T * data.v;  // (ν_c, q̇)
  data.hc = data.gc;
  data.hc.noalias() += data.Cc * data.work_nv;
}

}  // namespace toro::model
