#include "toro/wbc/whole_body_controller.hpp"

#include <toro/core/time.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "toro/core/enum_table.hpp"

namespace toro::wbc {
namespace {

constexpr int kFootRows = 11;  // normal, 4 friction, 4 CoP, 2 yaw
constexpr int kHandRows = 5;   // normal, 4 friction
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kInvSqrt2 = 0.70710678118654752440;

// Two unit tangents completing the unit normal n to a right-handed basis (t1, t2, n).
void tangents(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  Eigen::Index k = 0;
  n.cwiseAbs().minCoeff(&k);
  t1 = Eigen::Vector3d::Unit(k).cross(n).normalized();
  t2 = n.cross(t1);
}

// Adds weight * (u_r . f_r - u_l . f_l)^2 to the cost H: a difference of the two soles' forces (f_r in
// columns col_r.., f_l in col_l.., world axes) along u_r and u_l. Real-time safe (fixed-size vector).
void addSoleDifferenceCost(Eigen::MatrixXd& H, int col_r, int col_l, const Eigen::Vector3d& u_r,
                           const Eigen::Vector3d& u_l, double weight) noexcept {
  Eigen::Matrix<double, kNumQpVariables, 1> a = Eigen::Matrix<double, kNumQpVariables, 1>::Zero();
  a.segment<3>(col_r) = u_r;
  a.segment<3>(col_l) = -u_l;
  H.noalias() += weight * a * a.transpose();
}

// Bodies on the path from `body` to the root, as model joint indices (joint j moves body j + 1).
std::vector<int> pathJoints(const model::Model& model, int body) {
  std::vector<int> joints;
  for (int b = body; b > 0; b = model.parent[static_cast<std::size_t>(b)]) joints.push_back(b - 1);
  return joints;
}

}  // namespace

const char* toString(WbcStepStatus status) noexcept {
  return core::enumEntry<WbcStepStatus::kInvalidInput>(status, {"ok", "fallback", "failed", "invalid_input"},
                                                       "?");
}

WbcInput::WbcInput(const model::Model& model)
    : q(model::neutral(model)),
      v(Eigen::VectorXd::Zero(model.nv)),
      joint_position_cmd(Eigen::VectorXd::Zero(model.njoints)),
      joint_velocity_cmd(Eigen::VectorXd::Zero(model.njoints)) {}

WbcOutput::WbcOutput(const model::Model& model)
    : tau(Eigen::VectorXd::Zero(model.njoints)),
      tau_feedforward(Eigen::VectorXd::Zero(model.njoints)),
      tau_impedance(Eigen::VectorXd::Zero(model.njoints)),
      torque_saturated(static_cast<std::size_t>(model.njoints), 0) {
  for (auto& w : contact_wrenches) w.setZero();
}

WholeBodyController::WholeBodyController(const model::Model& model, WbcConfig config)
    : model_(model), config_(std::move(config)), data_(model), n_(model.njoints) {
  if (model.base_type != model::BaseType::kFloating) {
    throw std::invalid_argument("WholeBodyController: the model '" + model.name +
                                "' must have a floating base");
  }
  const int nv = model.nv;
  std::array<std::vector<int>, kContactCount> paths;
  for (int c = 0; c < kContactCount; ++c) {
    const int f = model.findFrame(kContactFrames[static_cast<std::size_t>(c)]);
    if (f < 0) {
      throw std::invalid_argument(std::string("WholeBodyController: the model '") + model.name +
                                  "' has no contact frame '" + kContactFrames[static_cast<std::size_t>(c)] +
                                  "'");
    }
    frame_[static_cast<std::size_t>(c)] = f;
    paths[static_cast<std::size_t>(c)] = pathJoints(model, model.frames[static_cast<std::size_t>(f)].body);
  }
  // Chain of a contact: its path minus every joint shared with another contact's path.
  for (int c = 0; c < kContactCount; ++c) {
    for (int j : paths[static_cast<std::size_t>(c)]) {
      bool shared = false;
      for (int d = 0; d < kContactCount; ++d) {
        if (d == c) continue;
        const auto& p = paths[static_cast<std::size_t>(d)];
        shared = shared || std::find(p.begin(), p.end(), j) != p.end();
      }
      if (!shared) chain_[static_cast<std::size_t>(c)].push_back(j);
    }
    std::sort(chain_[static_cast<std::size_t>(c)].begin(), chain_[static_cast<std::size_t>(c)].end());
  }

  int col = 0, row = 0;
  for (int c = 0; c < kContactCount; ++c) {
    const auto i = static_cast<std::size_t>(c);
    col_[i] = col;
    col += kContactDims[i];
    row_begin_[i] = row;
    rows_[i] = kContactDims[i] == 6 ? kFootRows : kHandRows;
    row += rows_[i];
  }
  torque_row_begin_ = row;
  const int n_rows = row + n_;

  tau_max_ = config_.torque_limit_fraction * model.effort_limit;
  kq_ = Eigen::VectorXd::Constant(n_, config_.joint_stiffness_default);
  dq_ = Eigen::VectorXd::Constant(n_, config_.joint_damping_default);
  for (const auto& [name, gains] : config_.joint_overrides) {
    const int j = model.findJoint(name);
    if (j < 0)
      throw WbcConfigError(config_.source + ": joint_impedance.joints." + name +
                           ": no such joint in the model");
    kq_[j] = gains[0];
    dq_[j] = gains[1];
  }
  safe_damping_ = Eigen::VectorXd::Constant(n_, config_.safe_damping_default);
  for (const auto& [name, gain] : config_.safe_damping_overrides) {
    const int j = model.findJoint(name);
    if (j < 0)
      throw WbcConfigError(config_.source + ": safe_damping.joints." + name + ": no such joint in the model");
    safe_damping_[j] = gain;
  }

  free_weight_ = Eigen::VectorXd::Ones(n_);
  q_ = Eigen::VectorXd::Zero(model.nq);
  nu_ = Eigen::VectorXd::Zero(nv);
  nu_cmd_ = Eigen::VectorXd::Zero(nv);
  nu_dot_cmd_ = Eigen::VectorXd::Zero(nv);
  tau_ff_ = Eigen::VectorXd::Zero(n_);
  tau_imp_ = Eigen::VectorXd::Zero(n_);
  chain_impedance_ = Eigen::VectorXd::Zero(n_);
  tau_raw_ = Eigen::VectorXd::Zero(n_);
  J6_ = Eigen::MatrixXd::Zero(6, nv);
  Jc_ = Eigen::MatrixXd::Zero(6, nv);
  G_ = Eigen::MatrixXd::Zero(6, kNumQpVariables);
  WG_ = Eigen::MatrixXd::Zero(6, kNumQpVariables);
  JtT_ = Eigen::MatrixXd::Zero(n_, kNumQpVariables);
  w_used_ = Eigen::VectorXd::Zero(kNumQpVariables);
  last_good_ = Eigen::VectorXd::Zero(kNumQpVariables);

  problem_.resize(kNumQpVariables, 0, n_rows);
  solver_.resize(kNumQpVariables, 0, n_rows);
  solver_.settings().max_iterations = config_.max_iterations;
}

void WholeBodyController::reset() noexcept {
  ramps_initialised_ = false;
  have_last_good_ = false;
  failed_ = false;
  fallback_ticks_ = 0;
  cold_start_ = true;
}

std::array<double, 2> WholeBodyController::normalForceBounds(int contact) const noexcept {
  return fn_bounds_[static_cast<std::size_t>(contact)];
}

bool WholeBodyController::validInput(const WbcInput& in) const noexcept {
  if (!in.q.allFinite() || !in.v.allFinite() || !in.com_position_cmd.allFinite() ||
      !in.com_velocity_cmd.allFinite() || !in.com_acceleration_cmd.allFinite() ||
      !in.waist_orientation_cmd.coeffs().allFinite() || !in.waist_angular_velocity_cmd.allFinite() ||
      !in.joint_position_cmd.allFinite() || !in.joint_velocity_cmd.allFinite()) {
    return false;
  }
  // Unit quaternions expected; a norm far from 1 means a corrupted sample, not rounding.
  const double nb = in.q.segment<4>(3).norm();
  const double nc = in.waist_orientation_cmd.norm();
  return std::abs(nb - 1.0) < 1e-3 && std::abs(nc - 1.0) < 1e-3;
}

void WholeBodyController::updateRamps(const WbcInput& in) noexcept {
  const double step = config_.control_period / config_.contact_ramp_time;
  for (int c = 0; c < kContactCount; ++c) {
    const auto i = static_cast<std::size_t>(c);
    const double target = in.active_contacts[i] ? 1.0 : 0.0;
    if (!ramps_initialised_) {
      ramp_[i] = target;
    } else if (ramp_[i] < target) {
      ramp_[i] = std::min(target, ramp_[i] + step);
    } else if (ramp_[i] > target) {
      ramp_[i] = std::max(target, ramp_[i] - step);
    }
    in_qp_[i] = in.active_contacts[i] || ramp_[i] > 0.0;
  }
  ramps_initialised_ = true;
  // Free-joint weights: chain joints of a contact in the QP get (1 − s).
  free_weight_.setOnes();
  for (int c = 0; c < kContactCount; ++c) {
    const auto i = static_cast<std::size_t>(c);
    if (!in_qp_[i]) continue;
    for (int j : chain_[i]) free_weight_[j] = std::min(free_weight_[j], 1.0 - ramp_[i]);
  }
}

void WholeBodyController::computeDesiredWrench(const WbcInput& in, WbcOutput& out) noexcept {
  const double m = model_.total_mass;
  const Eigen::Vector3d xc = data_.com;
  const Eigen::Vector3d xc_dot = nu_.head<3>();
  const Eigen::Vector3d omega = nu_.segment<3>(3);

  // eq. (5) linear: K_c Δx + D_c Δẋ per axis, zero on masked axes.
  model::Vector6d w_imp;
  for (int a = 0; a < 3; ++a) {
    w_imp[a] = in.com_impedance_mask[static_cast<std::size_t>(a)]
                   ? config_.com_stiffness[a] * (xc[a] - in.com_position_cmd[a]) +
                         config_.com_damping[a] * (xc_dot[a] - in.com_velocity_cmd[a])
                   : 0.0;
  }
  // eq. (5) angular: quaternion spring on (R_b^cmd)ᵀ R_b + damping (see the header).
  const Eigen::Quaterniond qb(q_[6], q_[3], q_[4], q_[5]);  // q_ holds a normalised quaternion
  const Eigen::Quaterniond qc = in.waist_orientation_cmd.normalized();
  Eigen::Quaterniond qe = qc.conjugate() * qb;
  if (qe.w() < 0.0) qe.coeffs() = -qe.coeffs();
  const Eigen::Vector3d e = qc * (2.0 * qe.w() * qe.vec());
  w_imp.tail<3>() = config_.waist_stiffness.cwiseProduct(e) +
                    config_.waist_damping.cwiseProduct(omega - in.waist_angular_velocity_cmd);

  // Feedforward eq. (6)/eq. (7).
  model::Vector6d w_ff;
  if (config_.feedforward == FeedforwardMode::kFull) {
    nu_cmd_.head<3>() = in.com_velocity_cmd;
    nu_cmd_.segment<3>(3) = in.waist_angular_velocity_cmd;
    nu_cmd_.tail(n_) = in.joint_velocity_cmd;
    nu_dot_cmd_.setZero();
    nu_dot_cmd_.head<3>() = in.com_acceleration_cmd;
    w_ff.noalias() = data_.Mc.topRows<6>() * nu_dot_cmd_;
    w_ff.noalias() += data_.Cc.topRows<6>() * nu_cmd_;
    tau_ff_.noalias() = data_.Mc.bottomRows(n_) * nu_dot_cmd_;
    tau_ff_.noalias() += data_.Cc.bottomRows(n_) * nu_cmd_;
  } else {
    w_ff.head<3>() = m * in.com_acceleration_cmd;
    w_ff.tail<3>().setZero();
    tau_ff_.setZero();
  }
  model::Vector6d minus_wg = model::Vector6d::Zero();
  minus_wg.head<3>() = -m * model_.gravity;

  w_des_ = w_ff + minus_wg - w_imp;  // eq. (6), sign derived in the header
  out.impedance_wrench = w_imp;
  out.feedforward_wrench = w_ff;
  out.com_wrench_desired = w_des_;
  out.tau_feedforward = tau_ff_;
}

void WholeBodyController::computeJointImpedance(const WbcInput& in, WbcOutput& out) noexcept {
  for (int j = 0; j < n_; ++j) {
    const int iq = model_.jointIdxQ(j), iv = model_.jointIdxV(j);
    double t =
        kq_[j] * (q_[iq] - in.joint_position_cmd[j]) + dq_[j] * (data_.v[iv] - in.joint_velocity_cmd[j]);
    // The impedance alone never asks for more than the joint may give: keeps rows eq. (22) consistent.
    t = std::clamp(t, -tau_max_[j], tau_max_[j]);
    chain_impedance_[j] = t;
    tau_imp_[j] = free_weight_[j] * t;
  }
  (void)out;  // out.tau_impedance is set after buildQp() added the hand chains' null-space part
}

void WholeBodyController::buildQp(const WbcOutput&) noexcept {
  qp::QpProblem& p = problem_;
  const auto& feet = config_.feet;
  const double cop_x = 0.5 * feet.sole_length - feet.cop_margin;
  const double cop_y = 0.5 * feet.sole_width - feet.cop_margin;

  G_.setZero();
  JtT_.setZero();
  p.C.setZero();
  p.lower.setConstant(-kInf);
  p.upper.setConstant(kInf);
  for (int c = 0; c < kContactCount; ++c) {
    const auto i = static_cast<std::size_t>(c);
    const int col = col_[i], dim = kContactDims[i];
    if (!in_qp_[i]) {
      p.lb.segment(col, dim).setZero();
      p.ub.segment(col, dim).setZero();
      fn_bounds_[i] = {0.0, 0.0};
      continue;
    }
    p.lb.segment(col, dim).setConstant(-kInf);
    p.ub.segment(col, dim).setConstant(kInf);

    // Ad and J' of eq. (2): the frame Jacobian in CoM coordinates.
    model::frameJacobian(model_, data_, frame_[i], J6_);
    model::rightMultiplyTinv(model_, data_, J6_, Jc_);
    G_.block(0, col, 6, dim) = Jc_.topLeftCorner(dim, 6).transpose();
    JtT_.middleCols(col, dim) = Jc_.topRightCorner(dim, n_).transpose();

    const double s = ramp_[i];
    int r = row_begin_[i];
    if (dim == 6) {
      const Eigen::Matrix3d R = data_.frame_pose[static_cast<std::size_t>(frame_[i])].linear();
      const Eigen::Vector3d tx = R.col(0), ty = R.col(1), nz = R.col(2);
      const double mu = feet.friction * kInvSqrt2;
      const double lo = s * feet.min_normal_force, hi = s * feet.max_normal_force;
      fn_bounds_[i] = {lo, hi};
      p.C.block<1, 3>(r, col) = nz.transpose();
      p.lower[r] = lo;
      p.upper[r] = hi;
      ++r;
      // Each limited component a·(f or τ) with |a·x| ≤ k n·f, as ±a·x − k n·f ≤ 0.
      const std::array<std::pair<Eigen::Vector3d, double>, 5> limited{
          {{tx, mu}, {ty, mu}, {tx, cop_y}, {ty, cop_x}, {nz, feet.yaw_torque_coefficient}}};
      for (int k = 0; k < 5; ++k) {
        const int off = k < 2 ? 0 : 3;  // friction rows act on f, the others on τ
        for (double sign : {1.0, -1.0}) {
          p.C.block<1, 3>(r, col + off) = sign * limited[static_cast<std::size_t>(k)].first.transpose();
          p.C.block<1, 3>(r, col) -= limited[static_cast<std::size_t>(k)].second * nz.transpose();
          p.upper[r] = 0.0;
          ++r;
        }
      }
    } else {
      const HandContactConfig& h = config_.hands[i - 2];
      Eigen::Vector3d t1, t2;
      tangents(h.normal, t1, t2);
      const double mu = h.friction * kInvSqrt2;
      const double lo = s * h.min_normal_force, hi = s * h.max_normal_force;
      fn_bounds_[i] = {lo, hi};
      p.C.block<1, 3>(r, col) = h.normal.transpose();
      p.lower[r] = lo;
      p.upper[r] = hi;
      ++r;
      for (const Eigen::Vector3d* t : {&t1, &t2}) {
        for (double sign : {1.0, -1.0}) {
          p.C.block<1, 3>(r, col) = sign * t->transpose() - mu * h.normal.transpose();
          p.upper[r] = 0.0;
          ++r;
        }
      }
    }
  }

  // Cost: ‖G x − w_des‖²_W + ε‖x‖² (+ even split of the sole normal forces).
  WG_.noalias() = config_.wrench_weights.asDiagonal() * G_;
  p.H.noalias() = G_.transpose() * WG_;
  p.H.diagonal().array() += config_.regularization;
  if (config_.even_split_weight > 0.0 && in_qp_[kRightSole] && in_qp_[kLeftSole]) {
    addSoleDifferenceCost(p.H, col_[kRightSole], col_[kLeftSole],
                          data_.frame_pose[static_cast<std::size_t>(frame_[kRightSole])].linear().col(2),
                          data_.frame_pose[static_cast<std::size_t>(frame_[kLeftSole])].linear().col(2),
                          config_.even_split_weight);
  }
  if (config_.squeeze_weight > 0.0 && in_qp_[kRightSole] && in_qp_[kLeftSole]) {
    // The internal force between the soles changes no CoM wrench: left to the wrench cost alone, the QP
    // uses it freely (to the friction bound) to shift load off joints on their eq. (22) limit, and a
    // realised force off the commanded one then slides a sole. Priced here like the even split.
    Eigen::Vector3d d = data_.frame_pose[static_cast<std::size_t>(frame_[kLeftSole])].translation() -
                        data_.frame_pose[static_cast<std::size_t>(frame_[kRightSole])].translation();
    d.z() = 0.0;
    if (const double len = d.norm(); len > 1e-6) {
      d /= len;
      addSoleDifferenceCost(p.H, col_[kRightSole], col_[kLeftSole], d, d, config_.squeeze_weight);
    }
  }
  p.g.noalias() = WG_.transpose() * w_des_;  // then negated in place: -(A*b) would evaluate into a temporary
  p.g = -p.g;

  addHandChainNullspaceImpedance();

  // eq. (22): −τ̄ − τ_ff + τ_imp ≤ −J'ᵀ x ≤ τ̄ − τ_ff + τ_imp.
  p.C.middleRows(torque_row_begin_, n_) = -JtT_;
  p.lower.segment(torque_row_begin_, n_) = -tau_max_ - tau_ff_ + tau_imp_;
  p.upper.segment(torque_row_begin_, n_) = tau_max_ - tau_ff_ + tau_imp_;
}

void WholeBodyController::addHandChainNullspaceImpedance() noexcept {
  // A hand is a 3-D point contact on a 6-joint arm: three of the arm's motions (the wrist, the elbow's
  // swivel) move no contact and are driven by no wrench of the QP, so nothing would hold them (seated on
  // the armrests the wrists turned onto their limits within 0.4 s). Their joint impedance is projected
  // into the null space of the hand's contact Jacobian, P = I − J_hᵀ (J_h J_hᵀ + λ I)⁻¹ J_h with J_h the
  // hand rows of J' on the arm's joints: a torque P t is balanced by no hand force (J_h P ≈ 0), so it
  // moves the arm along its self-motion without disturbing the wrench balance eq. (6). Scaled by the ramp s
  // (the (1 − s) part of the plain impedance fades out as the contact comes in).
  constexpr double kLambda = 1e-6;
  for (int c : {kRightHand, kLeftHand}) {
    const auto i = static_cast<std::size_t>(c);
    const double s = ramp_[i];
    const auto& chain = chain_[i];
    const int k = static_cast<int>(chain.size());
    if (!in_qp_[i] || s <= 0.0 || k == 0 || k > kMaxChainJoints) continue;
    Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxChainJoints> Jh(3, k);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxChainJoints, 1> t(k);
    for (int a = 0; a < k; ++a) {
      const int j = chain[static_cast<std::size_t>(a)];
      Jh.col(a) = JtT_.block<1, 3>(j, col_[i]).transpose();
      t[a] = chain_impedance_[j];
    }
    const Eigen::Matrix3d A = Jh * Jh.transpose() + kLambda * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d y = A.ldlt().solve(Jh * t);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxChainJoints, 1> tn = t;
    tn.noalias() -= Jh.transpose() * y;
    for (int a = 0; a < k; ++a) tau_imp_[chain[static_cast<std::size_t>(a)]] += s * tn[a];
  }
}

void WholeBodyController::finishTorques(const Eigen::Ref<const Eigen::VectorXd>& w, WbcOutput& out) noexcept {
  // eq. (7): τ = τ_ff − J'ᵀ w − S_fᵀ τ_f^imp, then clamped to ±τ̄ (a no-op up to tolerance when the QP is
  // optimal).
  tau_raw_ = tau_ff_ - tau_imp_;
  tau_raw_.noalias() -= JtT_ * w;
  for (int j = 0; j < n_; ++j) {
    const double lim = tau_max_[j];
    const double t = std::clamp(tau_raw_[j], -lim, lim);
    out.tau[j] = t;
    out.torque_saturated[static_cast<std::size_t>(j)] = std::abs(tau_raw_[j]) >= lim * (1.0 - 1e-6) ? 1 : 0;
  }
  out.com_wrench_achieved.noalias() = G_ * w;
  for (int c = 0; c < kContactCount; ++c) {
    const auto i = static_cast<std::size_t>(c);
    out.contact_wrenches[i].setZero();
    if (in_qp_[i]) out.contact_wrenches[i].head(kContactDims[i]) = w.segment(col_[i], kContactDims[i]);
  }
}

void WholeBodyController::fail(WbcOutput& out) noexcept {
  failed_ = true;
  out.status = WbcStepStatus::kFailed;
  out.tau.setZero();
  std::fill(out.torque_saturated.begin(), out.torque_saturated.end(), 0);
  for (auto& w : out.contact_wrenches) w.setZero();
  out.com_wrench_achieved.setZero();
}

WbcStepStatus WholeBodyController::step(const WbcInput& in, WbcOutput& out) noexcept {
  out.qp_run = false;
  out.qp_iterations = 0;
  out.qp_solve_time_us = 0.0;
  out.fallback_ticks = fallback_ticks_;
  if (!validInput(in)) {
    out.status = WbcStepStatus::kInvalidInput;
    out.qp_status = qp::QpStatus::kInvalidInput;
    out.tau.setZero();
    std::fill(out.torque_saturated.begin(), out.torque_saturated.end(), 0);
    return out.status;
  }
  if (failed_) {
    fail(out);
    return out.status;
  }

  // Model quantities at the current state.
  q_ = in.q;
  q_.segment<4>(3).normalize();
  model::forwardKinematics(model_, data_, q_, in.v);
  model::crba(model_, data_);
  model::computeCoriolisMatrix(model_, data_);
  model::computeGeneralizedGravity(model_, data_);
  model::centerOfMassJacobian(model_, data_);
  model::computeCentroidalCoordinates(model_, data_);
  nu_.noalias() = data_.T * in.v;

  updateRamps(in);
  for (int c = 0; c < kContactCount; ++c) {
    out.contact_in_qp[static_cast<std::size_t>(c)] = in_qp_[static_cast<std::size_t>(c)];
    out.contact_ramp[static_cast<std::size_t>(c)] = ramp_[static_cast<std::size_t>(c)];
  }
  computeDesiredWrench(in, out);
  computeJointImpedance(in, out);
  buildQp(out);
  out.tau_impedance = tau_imp_;

  const std::int64_t t0 = monotonicNs();
  const qp::QpStatus st = cold_start_ ? solver_.solve(problem_) : solver_.solveWarm(problem_);
  cold_start_ = false;
  out.qp_solve_time_us = 1e-3 * static_cast<double>(monotonicNs() - t0);
  out.qp_run = true;
  out.qp_status = st;
  out.qp_iterations = solver_.iterations();

  if (st == qp::QpStatus::kOptimal) {
    last_good_ = solver_.x();
    have_last_good_ = true;
    fallback_ticks_ = 0;
    w_used_ = last_good_;
    out.status = WbcStepStatus::kOk;
  } else if (have_last_good_ && fallback_ticks_ < config_.max_fallback_ticks) {
    ++fallback_ticks_;
    w_used_ = last_good_;
    // A contact that left the QP cannot keep its old wrench.
    for (int c = 0; c < kContactCount; ++c) {
      const auto i = static_cast<std::size_t>(c);
      if (!in_qp_[i]) w_used_.segment(col_[i], kContactDims[i]).setZero();
    }
    out.status = WbcStepStatus::kFallback;
  } else {
    out.fallback_ticks = fallback_ticks_;
    fail(out);
    return out.status;
  }
  out.fallback_ticks = fallback_ticks_;
  finishTorques(w_used_, out);
  return out.status;
}

}  // namespace toro::wbc
