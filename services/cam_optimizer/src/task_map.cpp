#include "toro/cam_optimizer/task_map.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace toro::cam {

CentroidalTaskMap::CentroidalTaskMap(const model::Model& model, double regularization)
    : model_(model), data_(model), eps_(regularization), nv_(model.nv), n_(model.njoints) {
  if (model.base_type != model::BaseType::kFloating) {
    throw std::invalid_argument("CentroidalTaskMap: the model '" + model.name +
                                "' must have a floating base");
  }
  if (!(regularization > 0.0)) {
    throw std::invalid_argument("CentroidalTaskMap: the regularization must be > 0");
  }
  std::array<std::vector<int>, kNumContacts> paths;
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const int f = model.findFrame(kContactFrames[c]);
    if (f < 0) {
      throw std::invalid_argument("CentroidalTaskMap: the model '" + model.name + "' has no contact frame '" +
                                  kContactFrames[c] + "'");
    }
    frame_[c] = f;
    for (int b = model.frames[static_cast<std::size_t>(f)].body; b > 0;
         b = model.parent[static_cast<std::size_t>(b)]) {
      paths[c].push_back(b - 1);  // joint b - 1 moves body b
    }
  }
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    for (int j : paths[c]) {
      bool shared = false;
      for (std::size_t d = 0; d < kNumContacts; ++d) {
        if (d != c) shared = shared || std::find(paths[d].begin(), paths[d].end(), j) != paths[d].end();
      }
      if (!shared) chain_[c].push_back(j);
    }
    std::sort(chain_[c].begin(), chain_[c].end());
    if (static_cast<int>(chain_[c].size()) < kContactDims[c]) {
      throw std::invalid_argument(std::string("CentroidalTaskMap: the chain of '") + kContactFrames[c] +
                                  "' has " + std::to_string(chain_[c].size()) + " joints, fewer than its " +
                                  std::to_string(kContactDims[c]) + " contact directions");
    }
  }
  contact_row_.fill(-1);
  free_row_.assign(static_cast<std::size_t>(n_), -1);
  on_chain_.assign(static_cast<std::size_t>(n_), 0);
  J6_ = Eigen::MatrixXd::Zero(6, nv_);
  J_ = Eigen::MatrixXd::Zero(nv_, nv_);
  A_ = Eigen::MatrixXd::Zero(3, nv_);
  G_ = Eigen::MatrixXd::Identity(nv_, nv_);
  AbarT_ = Eigen::MatrixXd::Zero(nv_, 3);
  llt_ = Eigen::LLT<Eigen::MatrixXd>(nv_);
  llt_.compute(G_);  // sizes the factor storage once
}

bool CentroidalTaskMap::compute(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const std::array<bool, kNumContacts>& contacts) noexcept {
  m_ = 0;
  if (q.size() != model_.nq || !q.allFinite()) return false;
  model::forwardKinematics(model_, data_, q);
  model::centerOfMassJacobian(model_, data_);  // data.Jcom, data.com: needed by rightMultiplyTinv
  model::computeCentroidalMap(model_, data_);  // data.Ag
  // A = Ag_ang T⁻¹ (eq. (8)).
  model::rightMultiplyTinv(model_, data_, data_.Ag.bottomRows<3>(), A_);

  // J of eq. (2).
  J_.setZero();
  J_.topLeftCorner<6, 6>().setIdentity();
  int row = 6;
  std::fill(on_chain_.begin(), on_chain_.end(), 0);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    contact_row_[c] = -1;
    if (!contacts[c]) continue;
    model::frameJacobian(model_, data_, frame_[c], J6_);
    model::rightMultiplyTinv(model_, data_, J6_, J6_);
    J_.middleRows(row, kContactDims[c]) = J6_.topRows(kContactDims[c]);
    contact_row_[c] = row;
    row += kContactDims[c];
    for (int j : chain_[c]) on_chain_[static_cast<std::size_t>(j)] = 1;
  }
  for (int j = 0; j < n_; ++j) {
    const auto i = static_cast<std::size_t>(j);
    free_row_[i] = -1;
    if (on_chain_[i]) continue;
    J_(row, 6 + j) = 1.0;
    free_row_[i] = row++;
  }
  m_ = row;  // ≤ nv: every contact removes at least as many joints from q̇_f as it adds rows to ν

  // Āᵀ = (J Jᵀ + ε I)⁻¹ J Aᵀ (pseudo-inverse form of eq. (8); exact inverse for a square J up to ε).
  // The zero rows m..nv-1 of J give ε on the diagonal and zero right-hand sides: their rows of Āᵀ are 0.
  G_.noalias() = J_ * J_.transpose();
  G_.diagonal().array() += eps_;
  llt_.compute(G_);
  if (llt_.info() != Eigen::Success) return false;
  AbarT_.noalias() = J_ * A_.transpose();
  llt_.solveInPlace(AbarT_);
  return A_.allFinite() && AbarT_.allFinite();
}

}  // namespace toro::cam
