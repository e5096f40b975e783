#include "test_support.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace toro::sim::test {

namespace tm = toro::model;

ScenarioConfig shippedScenario(const std::string& name) {
  return loadScenario(std::string(TORO_SIM_CONFIG_DIR) + "/scenarios/" + name + ".yaml");
}
PhysicsConfig shippedPhysics() {
  return core::loadConfig<PhysicsConfig>(std::string(TORO_SIM_CONFIG_DIR) + "/physics.yaml");
}

PostureHoldController::PostureHoldController(const tm::Model& model, const Eigen::VectorXd& q_ref,
                                             std::vector<Support> supports, double kp_per_effort, double zeta)
    : model_(model), data_(model), q_ref_(q_ref) {
  tm::forwardKinematics(model_, data_, q_ref_);
  tm::crba(model_, data_);
  // Articulated (effective) inertia of each joint with the rest of the robot free: 1 / (M^-1)_jj. The
  // gains are held for one control period, so the closed loop of the lightest joints (wrists) needs
  // omega * dt well below 1: Kp <= (0.25 / dt)^2 m_eff with dt = 1 ms.
  const Eigen::MatrixXd Minv = data_.M.inverse();
  const int n = model_.njoints;
  kp_.resize(n);
  kd_.resize(n);
  for (int j = 0; j < n; ++j) {
    const int i = model_.jointIdxV(j);
    const double m_eff = 1.0 / Minv(i, i);
    kp_(j) = std::min(kp_per_effort * model_.effort_limit(j), 250.0 * 250.0 * m_eff);
    kd_(j) = 2.0 * zeta * std::sqrt(kp_(j) * m_eff);
  }
  for (const auto& s : supports) {
    frames_.push_back(model_.frameId(s.frame));
    six_d_.push_back(s.frame.find("sole") != std::string::npos);
    normals_.push_back(s.normal);
  }
}

void PostureHoldController::compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                    std::vector<double>& tau) {
  tm::forwardKinematics(model_, data_, q);
  const Eigen::VectorXd g = tm::computeGeneralizedGravity(model_, data_);
  Eigen::VectorXd tg = g.tail(model_.njoints);
  if (!frames_.empty()) {
    int rows = 0;
    for (bool s : six_d_) rows += s ? 6 : 3;
    Eigen::MatrixXd Jc(rows, model_.nv);
    Eigen::MatrixXd J(6, model_.nv);
    int r = 0;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      tm::frameJacobian(model_, data_, frames_[i], J);
      const int k = six_d_[i] ? 6 : 3;
      Jc.middleRows(r, k) = J.topRows(k);
      r += k;
    }
    // Weighted minimum norm F = B y, min |y|: B scales the components that should stay small by 0.1.
    Eigen::MatrixXd B = Eigen::MatrixXd::Identity(rows, rows);
    r = 0;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      if (six_d_[i]) {
        B.block<3, 3>(r + 3, r + 3) *= 0.1;
      } else if (normals_[i].norm() > 0) {
        const Eigen::Vector3d n = normals_[i].normalized();
        const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
        B.block<3, 1>(r, r) = n;
        B.block<3, 1>(r, r + 1) = 0.1 * t1;
        B.block<3, 1>(r, r + 2) = 0.1 * t2;
      }
      r += six_d_[i] ? 6 : 3;
    }
    const Eigen::MatrixXd A = Jc.leftCols(6).transpose() * B;  // 6 x rows
    const Eigen::VectorXd F = B * A.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(g.head<6>());
    tg -= Jc.rightCols(model_.njoints).transpose() * F;
  }
  tau.resize(static_cast<std::size_t>(model_.njoints));
  for (int j = 0; j < model_.njoints; ++j) {
    tau[static_cast<std::size_t>(j)] = kp_(j) * (q_ref_(model_.jointIdxQ(j)) - q(model_.jointIdxQ(j))) -
                                       kd_(j) * v(model_.jointIdxV(j)) + tg(j);
  }
}

double totalEnergy(const tm::Model& model, tm::Data& data, const Eigen::VectorXd& q,
                   const Eigen::VectorXd& v) {
  tm::forwardKinematics(model, data, q, v);
  return tm::kineticEnergy(model, data) + tm::potentialEnergy(model, data);
}

}  // namespace toro::sim::test
