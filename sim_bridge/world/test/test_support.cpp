#include "test_support.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace toro::sim::test {

namespace tm = toro::model;

ScenarioConfig shippedScenario(const std::string& name) {
  return loadScenario(std::string(TORO_SIM_CONFIG_DIR) + "/scenarios/" + name + ".yaml");
}
PhysicsConfig shippedPhysics() { return loadPhysicsConfig(std::string(TORO_SIM_CONFIG_DIR) + "/physics.yaml"); }

PostureHoldController::PostureHoldController(const tm::Model& model, const Eigen::VectorXd& q_ref,
                                             std::vector<std::string> support_frames, double kp_per_effort,
                                             double zeta)
    : model_(model), data_(model), q_ref_(q_ref) {
  tm::forwardKinematics(model_, data_, q_ref_);
  tm::crba(model_, data_);
  const int n = model_.njoints;
  kp_.resize(n);
  kd_.resize(n);
  for (int j = 0; j < n; ++j) {
    kp_(j) = kp_per_effort * model_.effort_limit(j);
    const double m = data_.M(model_.jointIdxV(j), model_.jointIdxV(j));
    kd_(j) = 2.0 * zeta * std::sqrt(kp_(j) * m);
  }
  for (const auto& f : support_frames) {
    frames_.push_back(model_.frameId(f));
    six_d_.push_back(f.find("sole") != std::string::npos);
  }
}

void PostureHoldController::compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, std::vector<double>& tau) {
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
    const Eigen::MatrixXd JbT = Jc.leftCols(6).transpose();  // 6 x rows
    const Eigen::VectorXd F = JbT.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(g.head<6>());
    tg -= Jc.rightCols(model_.njoints).transpose() * F;
  }
  tau.resize(static_cast<std::size_t>(model_.njoints));
  for (int j = 0; j < model_.njoints; ++j) {
    tau[static_cast<std::size_t>(j)] = kp_(j) * (q_ref_(model_.jointIdxQ(j)) - q(model_.jointIdxQ(j))) -
                                       kd_(j) * v(model_.jointIdxV(j)) + tg(j);
  }
}

double totalEnergy(const tm::Model& model, tm::Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  tm::forwardKinematics(model, data, q, v);
  return tm::kineticEnergy(model, data) + tm::potentialEnergy(model, data);
}

}  // namespace toro::sim::test
