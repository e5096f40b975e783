#include "toro/cam_optimizer/optimizer.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "toro/core/enum_table.hpp"

namespace toro::cam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnitTolerance = 1e-3;  // |‖q‖ − 1| beyond this: a corrupted quaternion, not rounding

bool isUnit(const Eigen::Quaterniond& q) noexcept {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) < kUnitTolerance;
}

// Rotation vector (log map, shortest way) of a unit quaternion.
Eigen::Vector3d rotationVector(Eigen::Quaterniond q) noexcept {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

// Unit quaternion of the rotation vector phi (exponential map).
Eigen::Quaterniond fromRotationVector(const Eigen::Vector3d& phi) noexcept {
  const double a = phi.norm();
  const double k = a < 1e-12 ? 0.5 : std::sin(0.5 * a) / a;
  return Eigen::Quaterniond(std::cos(0.5 * a), k * phi.x(), k * phi.y(), k * phi.z());
}

bool optimisedPhase(Phase p) noexcept {
  return p == Phase::kPush || p == Phase::kRise;
}

// w_i of the QP cost: the waist's for the 3 angular velocities, the arms' for the 12 arm joints.
double variableWeight(const OptimizerConfig& c, int i) noexcept {
  return i < 3 ? c.weight_waist : c.weight_arms;
}

// n_eq = 3: eq. (9) an equality; 0: eq. (9) weighted in the cost (fillQp adds it to H and g).
void setupProblem(qp::QpProblem& p, qp::QpSolver& s, int n, int n_eq, const OptimizerConfig& c) {
  p.resize(n, n_eq, 0);
  s.resize(n, n_eq, 0);
  s.settings().max_iterations = c.qp_max_iterations;
  // With eq. (9) an equality H = diag(w_i) + w_rate I is constant: the solver factorises it once.
  p.H.setZero();
  for (int i = 0; i < n; ++i) p.H(i, i) = variableWeight(c, i) + c.weight_rate;
}

}  // namespace

const char* toString(MotionStatus s) noexcept {
  return core::enumEntry<MotionStatus::kFailed>(s, {"passthrough", "optimal", "fallback", "failed"}, "?");
}

const char* toString(MotionNote n) noexcept {
  return core::enumEntry<MotionNote::kStandingHandBack>(
      n,
      {"none", "disabled", "phase", "invalid reference", "invalid estimate", "invalid cam_ref",
       "invalid time", "A-bar failed", "qp failed", "standing hand-back"},
      "?");
}

MotionOptimizer::MotionOptimizer(const model::Model& model, OptimizerConfig config)
    : config_(std::move(config)), map_(model, config_.jacobian_regularization) {
  const OptimizerConfig& c = config_;
  if (!(c.weight_waist > 0.0) || !(c.weight_arms > 0.0) || !(c.weight_rate >= 0.0) || !(c.kp_waist >= 0.0) ||
      !(c.kp_arms >= 0.0) || !(c.waist_angular_velocity_limit > 0.0) || !(c.arm_velocity_fraction > 0.0) ||
      !(c.dt_min > 0.0) || !(c.dt_max >= c.dt_min) || c.qp_max_iterations < 1 ||
      !(c.cam_weight_double_support >= 0.0) || !std::isfinite(c.cam_weight_double_support)) {
    throw std::invalid_argument("MotionOptimizer: invalid configuration from " + c.source);
  }
  if (model.njoints != static_cast<int>(kNumJoints)) {
    throw std::invalid_argument("MotionOptimizer: the model '" + model.name + "' has " +
                                std::to_string(model.njoints) + " joints, the message layout " +
                                std::to_string(kNumJoints));
  }
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (model.joint_names[j] != kJointNames[j]) {
      throw std::invalid_argument("MotionOptimizer: joint " + std::to_string(j) + " of the model is '" +
                                  model.joint_names[j] + "', the message layout expects '" +
                                  std::string(kJointNames[j]) + "'");
    }
  }
  for (std::size_t a = 0; a < kArmJointNames.size(); ++a) {
    const int j = model.findJoint(kArmJointNames[a]);
    if (j < 0) {
      throw std::invalid_argument(std::string("MotionOptimizer: the model has no arm joint '") +
                                  kArmJointNames[a] + "'");
    }
    arm_joint_[a] = j;
    arm_vmax_[a] = c.arm_velocity_fraction * model.velocity_limit[j];
    arm_qmin_[a] = model.lower_position_limit[j];
    arm_qmax_[a] = model.upper_position_limit[j];
  }
  setupProblem(problem_contacts_, solver_contacts_, 3, 3, c);
  setupProblem(problem_double_, solver_double_, kMaxVariables, c.cam_weight_double_support > 0.0 ? 0 : 3, c);
  q_ = model::neutral(model);
  xu_ = Eigen::VectorXd::Zero(model.nv);
}

void MotionOptimizer::reset() noexcept {
  have_state_ = false;
  prev_double_ = false;
  last_instance_ = 0;
  fallback_consecutive_ = fallback_total_ = failed_total_ = 0;
}

bool MotionOptimizer::validReferences(const MotionInput& in) const noexcept {
  return in.num_joint_refs == kNumJoints && in.com_position_ref.allFinite() &&
         in.com_velocity_ref.allFinite() && in.com_acceleration_ref.allFinite() &&
         isUnit(in.waist_orientation_ref) && in.waist_angular_velocity_ref.allFinite() &&
         in.joint_position_ref.allFinite() && in.joint_velocity_ref.allFinite();
}

void MotionOptimizer::passReferences(const MotionInput& in, MotionOutput& out) const noexcept {
  out.active_contacts = in.active_contacts;
  out.com_position = in.com_position_ref;
  out.com_velocity = in.com_velocity_ref;
  out.com_acceleration = in.com_acceleration_ref;
  out.com_impedance_mask = in.com_impedance_mask;
  out.waist_orientation = in.waist_orientation_ref.normalized();
  out.waist_angular_velocity = in.waist_angular_velocity_ref;
  out.joint_position = in.joint_position_ref;
  out.joint_velocity = in.joint_velocity_ref;
  out.cam_ref = in.cam_ref.allFinite() ? in.cam_ref : Eigen::Vector3d::Zero();
  out.cam_achieved.setZero();
}

void MotionOptimizer::handBack(const MotionInput& in, MotionOutput& out) noexcept {
  // STANDING: from the last optimised command (R_opt, q_arm^opt) to the references along a quintic time
  // scaling s(τ) in standing_hand_back_time; ω and q̇ carry the scaling's rate so the command is smooth.
  if (!handing_back_) {
    handing_back_ = true;
    hand_back_t0_ = in.time;
    R_hand_back_ = R_opt_;
    q_hand_back_ = q_arm_;
    if (!prev_double_) {  // the arms were never optimised: they hand back from their references
      for (std::size_t a = 0; a < kArmJointNames.size(); ++a) {
        q_hand_back_[a] = in.joint_position_ref[static_cast<Eigen::Index>(arm_joint_[a])];
      }
    }
    have_state_ = false;  // a later optimised phase starts from the references
  }
  passReferences(in, out);
  const double T = config_.standing_hand_back_time;
  const double tau = std::clamp((in.time - hand_back_t0_) / T, 0.0, 1.0);
  const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  const double ds = 30.0 * tau * tau * (1.0 - 2.0 * tau + tau * tau) / T;
  const Eigen::Quaterniond R_ref = in.waist_orientation_ref.normalized();
  const Eigen::Vector3d phi = rotationVector(R_ref * R_hand_back_.conjugate());  // world axes
  out.waist_orientation = (fromRotationVector(s * phi) * R_hand_back_).normalized();
  out.waist_angular_velocity = ds * phi + s * in.waist_angular_velocity_ref;
  for (std::size_t a = 0; a < kArmJointNames.size(); ++a) {
    const auto j = static_cast<Eigen::Index>(arm_joint_[a]);
    const double d = in.joint_position_ref[j] - q_hand_back_[a];
    out.joint_position[j] = q_hand_back_[a] + s * d;
    out.joint_velocity[j] = ds * d + s * in.joint_velocity_ref[j];
  }
  out.status = MotionStatus::kPassThrough;
  out.note = MotionNote::kStandingHandBack;
  fallback_consecutive_ = 0;
  remember(out);
}

void MotionOptimizer::remember(MotionOutput& out) noexcept {
  last_com_position_ = out.com_position;
  last_waist_ = out.waist_orientation;
  last_joint_position_ = out.joint_position;
  out.fallback_consecutive = fallback_consecutive_;
  out.fallback_total = fallback_total_;
  out.failed_total = failed_total_;
}

void MotionOptimizer::fail(const MotionInput& in, MotionOutput& out) noexcept {
  auto pick = [](double v, double held) { return std::isfinite(v) ? v : held; };
  out.status = MotionStatus::kFailed;
  out.note = MotionNote::kInvalidReference;
  out.active_contacts = in.active_contacts;
  out.com_impedance_mask = in.com_impedance_mask;
  for (int a = 0; a < 3; ++a) {
    out.com_position[a] = pick(in.com_position_ref[a], last_com_position_[a]);
    out.com_velocity[a] = pick(in.com_velocity_ref[a], 0.0);
    out.com_acceleration[a] = pick(in.com_acceleration_ref[a], 0.0);
    out.waist_angular_velocity[a] = pick(in.waist_angular_velocity_ref[a], 0.0);
    out.cam_ref[a] = pick(in.cam_ref[a], 0.0);
  }
  out.waist_orientation =
      isUnit(in.waist_orientation_ref) ? in.waist_orientation_ref.normalized() : last_waist_;
  const std::size_t n = std::min(in.num_joint_refs, kNumJoints);
  for (std::size_t k = 0; k < kNumJoints; ++k) {
    const auto j = static_cast<Eigen::Index>(k);
    out.joint_position[j] =
        k < n ? pick(in.joint_position_ref[j], last_joint_position_[j]) : last_joint_position_[j];
    out.joint_velocity[j] = k < n ? pick(in.joint_velocity_ref[j], 0.0) : 0.0;
  }
  out.cam_achieved.setZero();
  have_state_ = false;
  if (config_.enabled && optimisedPhase(in.phase)) {  // a fallback of the optimiser
    ++fallback_consecutive_;
    ++fallback_total_;
  } else {
    fallback_consecutive_ = 0;
  }
  ++failed_total_;
  remember(out);
}

void MotionOptimizer::fallBack(const MotionInput& in, MotionNote note, const Eigen::Vector3d& cam,
                               MotionOutput& out) noexcept {
  passReferences(in, out);
  out.cam_achieved = cam;
  out.status = MotionStatus::kFallback;
  out.note = note;
  have_state_ = false;  // the next optimised tick starts from the references just commanded
  ++fallback_consecutive_;
  ++fallback_total_;
  remember(out);
}

void MotionOptimizer::step(const MotionInput& in, MotionOutput& out) noexcept {
  clearDiagnostics(in, out);
  if (answeredWithoutQp(in, out)) return;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Instance inst;
  inst.double_support = out.double_support;
  if (!computeTaskMap(in, inst)) {
    fallBack(in, MotionNote::kTaskMapFailed, zero, out);
    return;
  }
  const Eigen::Quaterniond R_ref = in.waist_orientation_ref.normalized();
  integrateState(in, inst, R_ref, out);
  const Eigen::Vector3d cam_u = unchangedCam(in, inst);

  // QP of eq. (9), eq. (10).
  qp::QpProblem& p = inst.double_support ? problem_double_ : problem_contacts_;
  qp::QpSolver& s = inst.double_support ? solver_double_ : solver_contacts_;
  VariableVector xref = VariableVector::Zero();
  fillQp(in, inst, R_ref, cam_u, p, xref, out);
  const qp::QpStatus st = solveQp(inst, p, s);
  const int k = inst.variables;
  out.qp_variables = k;
  out.qp_status = st;
  out.qp_iterations = s.iterations();
  const auto x = s.x().head(k);
  if (st != qp::QpStatus::kOptimal || !x.allFinite()) {
    Eigen::Vector3d cam_refs = cam_u;  // the CAM the references imply
    cam_refs.noalias() += cam_map_.leftCols(k) * xref.head(k);
    fallBack(in, MotionNote::kQpFailed, cam_refs.allFinite() ? cam_refs : zero, out);
    return;
  }
  writeCommand(in, inst, cam_u, s, out);
  boundRateChange(inst, p, s, out);
  keepSolution(in, inst, s, out);
}

void MotionOptimizer::clearDiagnostics(const MotionInput& in, MotionOutput& out) const noexcept {
  out.note = MotionNote::kNone;
  out.qp_variables = 0;
  out.qp_status = qp::QpStatus::kOptimal;
  out.qp_iterations = 0;
  out.double_support = !in.active_contacts[2] && !in.active_contacts[3];
  out.dt = 0.0;
  out.cam_residual = 0.0;
  out.rate_change = 0.0;
  out.rate_change_bound = kInf;
  out.xa_opt.setZero();
  out.xa_desired.setZero();
  out.xa_prev.setZero();
}

bool MotionOptimizer::answeredWithoutQp(const MotionInput& in, MotionOutput& out) noexcept {
  const OptimizerConfig& c = config_;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  if (!validReferences(in)) {
    fail(in, out);
    return true;
  }
  if (c.enabled && in.phase == Phase::kStanding && (have_state_ || handing_back_)) {
    handBack(in, out);
    return true;
  }
  handing_back_ = false;
  if (!c.enabled || !optimisedPhase(in.phase)) {
    passReferences(in, out);
    out.status = MotionStatus::kPassThrough;
    out.note = c.enabled ? MotionNote::kPhase : MotionNote::kDisabled;
    have_state_ = false;  // the push starts from the references
    fallback_consecutive_ = 0;
    remember(out);
    return true;
  }
  if (!in.estimate_valid || in.num_joint_estimates != kNumJoints || !in.base_position.allFinite() ||
      !isUnit(in.base_orientation) || !in.joint_position.allFinite()) {
    fallBack(in, MotionNote::kInvalidEstimate, zero, out);
    return true;
  }
  if (!std::isfinite(in.time)) {
    fallBack(in, MotionNote::kInvalidTime, zero, out);
    return true;
  }
  if (!in.cam_ref.allFinite()) {
    fallBack(in, MotionNote::kInvalidCamReference, zero, out);
    return true;
  }
  return false;
}

bool MotionOptimizer::computeTaskMap(const MotionInput& in, Instance& inst) noexcept {
  // Ā at the estimated configuration, eq. (8).
  const Eigen::Quaterniond qb = in.base_orientation.normalized();
  q_.head<3>() = in.base_position;
  q_[3] = qb.x();
  q_[4] = qb.y();
  q_[5] = qb.z();
  q_[6] = qb.w();
  q_.tail(static_cast<Eigen::Index>(kNumJoints)) = in.joint_position;
  if (!map_.compute(q_, in.active_contacts)) return false;
  inst.variables = inst.double_support ? kMaxVariables : 3;
  inst.row[0] = 3;
  inst.row[1] = 4;
  inst.row[2] = 5;
  if (inst.double_support) {
    for (int a = 0; a < kNumArmJoints; ++a) {
      inst.row[static_cast<std::size_t>(3 + a)] = map_.freeJointRow(arm_joint_[static_cast<std::size_t>(a)]);
      if (inst.row[static_cast<std::size_t>(3 + a)] < 0)  // cannot happen with both hands out of the set
        return false;
    }
  }
  return true;
}

void MotionOptimizer::integrateState(const MotionInput& in, const Instance& inst,
                                     const Eigen::Quaterniond& R_ref, MotionOutput& out) noexcept {
  // Integrated state x_a^opt (see the header).
  const OptimizerConfig& c = config_;
  const bool ds = inst.double_support;
  if (have_state_) {
    out.dt = std::clamp(in.time - t_prev_, c.dt_min, c.dt_max);
    R_opt_ = fromRotationVector(out.dt * omega_prev_) * R_opt_;
    R_opt_.normalize();
    for (std::size_t a = 0; ds && a < kArmJointNames.size(); ++a) {
      const auto j = static_cast<Eigen::Index>(arm_joint_[a]);
      if (prev_double_) {
        const double qd = qd_arm_prev_[a];
        double qn = q_arm_[a] + out.dt * qd;
        // Stay inside the URDF limits (never pushed further out when a reference started outside).
        if (qd > 0.0) qn = std::min(qn, std::max(q_arm_[a], arm_qmax_[a]));
        if (qd < 0.0) qn = std::max(qn, std::min(q_arm_[a], arm_qmin_[a]));
        q_arm_[a] = qn;
      } else {  // the hand-over: start from the references the command equalled until now
        q_arm_[a] = in.joint_position_ref[j];
        qd_arm_prev_[a] = in.joint_velocity_ref[j];
      }
    }
  } else {
    R_opt_ = R_ref;
    omega_prev_ = in.waist_angular_velocity_ref;
    for (std::size_t a = 0; a < kArmJointNames.size(); ++a) {
      const auto j = static_cast<Eigen::Index>(arm_joint_[a]);
      q_arm_[a] = in.joint_position_ref[j];
      qd_arm_prev_[a] = in.joint_velocity_ref[j];
    }
  }
}

Eigen::Vector3d MotionOptimizer::unchangedCam(const MotionInput& in, const Instance& inst) noexcept {
  // ẋ_u^ref in the rows of ẋ (adjusted rows and contact rows 0) and the unchanged CAM Ā_u ẋ_u^ref.
  xu_.setZero();
  xu_.head<3>() = in.com_velocity_ref;
  for (std::size_t jj = 0; jj < kNumJoints; ++jj) {
    const int r = map_.freeJointRow(static_cast<int>(jj));
    if (r >= 0) xu_[r] = in.joint_velocity_ref[static_cast<Eigen::Index>(jj)];
  }
  for (int i = 3; i < inst.variables; ++i) xu_[inst.row[static_cast<std::size_t>(i)]] = 0.0;
  const Eigen::MatrixXd& AbT = map_.abarTransposed();
  Eigen::Vector3d cam_u;
  cam_u.noalias() = AbT.transpose() * xu_;
  return cam_u;
}

void MotionOptimizer::fillQp(const MotionInput& in, const Instance& inst, const Eigen::Quaterniond& R_ref,
                             const Eigen::Vector3d& cam_u, qp::QpProblem& p, VariableVector& xref,
                             MotionOutput& out) noexcept {
  const OptimizerConfig& c = config_;
  const bool ds = inst.double_support;
  VariableVector& d = out.xa_desired;
  VariableVector& prev = out.xa_prev;
  const Eigen::Vector3d e_R = rotationVector(R_ref * R_opt_.conjugate());
  d.head<3>() = in.waist_angular_velocity_ref + c.kp_waist * e_R;
  xref.head<3>() = in.waist_angular_velocity_ref;
  prev.head<3>() = omega_prev_;
  for (int i = 0; i < 3; ++i) {
    p.lb[i] = -c.waist_angular_velocity_limit;
    p.ub[i] = c.waist_angular_velocity_limit;
  }
  for (int a = 0; ds && a < kNumArmJoints; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const auto j = static_cast<Eigen::Index>(arm_joint_[ua]);
    d[3 + a] = in.joint_velocity_ref[j] + c.kp_arms * (in.joint_position_ref[j] - q_arm_[ua]);
    xref[3 + a] = in.joint_velocity_ref[j];
    prev[3 + a] = qd_arm_prev_[ua];
    p.lb[3 + a] = std::max(-arm_vmax_[ua], std::min(0.0, (arm_qmin_[ua] - q_arm_[ua]) / c.dt_max));
    p.ub[3 + a] = std::min(arm_vmax_[ua], std::max(0.0, (arm_qmax_[ua] - q_arm_[ua]) / c.dt_max));
  }
  const Eigen::MatrixXd& AbT = map_.abarTransposed();
  const int k = inst.variables;
  for (int i = 0; i < k; ++i) {
    const double w = variableWeight(c, i);
    p.g[i] = -(w * d[i] + c.weight_rate * prev[i]);
    cam_map_.col(i) = AbT.row(inst.row[static_cast<std::size_t>(i)]).transpose();
  }
  cam_target_ = in.cam_ref - cam_u;  // eq. (9): Ā_a ẋ_a = l_c^ref − Ā_u ẋ_u^ref
  if (p.numEqualities() == 3) {
    p.A_eq = cam_map_.leftCols(k);
    p.b_eq = cam_target_;
    return;
  }
  // Weighted eq. (9) (cam_weight_double_support > 0): + ½ w_l ‖Ā_a ẋ_a − (l_c^ref − Ā_u ẋ_u^ref)‖².
  const double wl = c.cam_weight_double_support;
  p.H.noalias() = wl * cam_map_.leftCols(k).transpose() * cam_map_.leftCols(k);
  for (int i = 0; i < k; ++i) p.H(i, i) += variableWeight(c, i) + c.weight_rate;
  p.g.head(k).noalias() -= wl * cam_map_.leftCols(k).transpose() * cam_target_;
}

qp::QpStatus MotionOptimizer::solveQp(const Instance& inst, const qp::QpProblem& p,
                                      qp::QpSolver& s) noexcept {
  if (last_instance_ == inst.variables) return s.solveWarm(p);
  if (last_instance_ != 0) {  // instance switch (§IV-A): seed with the other's active ω_b bounds
    const qp::QpSolver& other = inst.double_support ? solver_contacts_ : solver_double_;
    std::size_t nw = 0;
    for (const qp::ActiveConstraint& a : other.activeSet()) {
      if (a.kind == qp::ConstraintKind::kBound && a.index < 3 && nw < warm_.size()) warm_[nw++] = a;
    }
    return s.solve(p, std::span<const qp::ActiveConstraint>(warm_.data(), nw));
  }
  return s.solve(p);
}

void MotionOptimizer::writeCommand(const MotionInput& in, const Instance& inst, const Eigen::Vector3d& cam_u,
                                   const qp::QpSolver& s, MotionOutput& out) const noexcept {
  const bool ds = inst.double_support;
  const int k = inst.variables;
  const auto x = s.x().head(k);
  passReferences(in, out);
  out.waist_orientation = R_opt_;
  out.waist_angular_velocity = x.head<3>();
  for (int a = 0; ds && a < kNumArmJoints; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const auto j = static_cast<Eigen::Index>(arm_joint_[ua]);
    out.joint_position[j] = q_arm_[ua];
    out.joint_velocity[j] = x[3 + a];
  }
  out.cam_achieved = cam_u;
  out.cam_achieved.noalias() += cam_map_.leftCols(k) * x;
  out.cam_residual = (out.cam_achieved - in.cam_ref).norm();
  out.xa_opt.head(k) = x;
  out.rate_change = (x - out.xa_prev.head(k)).norm();
}

void MotionOptimizer::boundRateChange(const Instance& inst, const qp::QpProblem& p, const qp::QpSolver& s,
                                      MotionOutput& out) const noexcept {
  // The bound B of the header on ‖ẋ_a^opt − ẋ_a^prev‖ (valid while no box bound is active).
  const OptimizerConfig& c = config_;
  const bool ds = inst.double_support;
  const int k = inst.variables;
  const VariableVector& d = out.xa_desired;
  const VariableVector& prev = out.xa_prev;
  bool bound_active = false;
  for (const qp::ActiveConstraint& a : s.activeSet())
    bound_active = bound_active || a.kind == qp::ConstraintKind::kBound;
  if (bound_active) return;
  const double wmin = ds ? std::min(c.weight_waist, c.weight_arms) : c.weight_waist;
  const double hmin = wmin + c.weight_rate;
  if (p.numEqualities() == 0) {  // eq. (9) weighted: B_w of the header
    VariableVector we = VariableVector::Zero();
    for (int i = 0; i < k; ++i) we[i] = variableWeight(c, i) * (d[i] - prev[i]);
    Eigen::Vector3d r = cam_target_;
    r.noalias() -= cam_map_.leftCols(k) * prev.head(k);
    we.head(k).noalias() += c.cam_weight_double_support * cam_map_.leftCols(k).transpose() * r;
    out.rate_change_bound = we.norm() / hmin;
    return;
  }
  // eq. (9) an equality: A_eq, b_eq are cam_map_'s k columns and cam_target_ (fillQp), read from there as
  // in the weighted branch.
  const auto A = cam_map_.leftCols(k);
  Eigen::Matrix3d AAt;
  AAt.noalias() = A * A.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(AAt, Eigen::EigenvaluesOnly);
  const double sigma2 = eig.eigenvalues()[0];
  const double wmax = ds ? std::max(c.weight_waist, c.weight_arms) : c.weight_waist;
  const double hmax = wmax + c.weight_rate;
  Eigen::Vector3d r = cam_target_;
  r.noalias() -= A * prev.head(k);
  double pull = 0.0;
  for (int i = 0; i < k; ++i) {
    const double w = variableWeight(c, i);
    const double e = d[i] - prev[i];
    pull += w * w * e * e / (w + c.weight_rate);
  }
  if (sigma2 > 0.0) out.rate_change_bound = std::sqrt(pull / hmin + r.squaredNorm() * hmax / (hmin * sigma2));
}

void MotionOptimizer::keepSolution(const MotionInput& in, const Instance& inst, const qp::QpSolver& s,
                                   MotionOutput& out) noexcept {
  const bool ds = inst.double_support;
  const auto x = s.x().head(inst.variables);
  omega_prev_ = x.head<3>();
  for (int a = 0; ds && a < kNumArmJoints; ++a) qd_arm_prev_[static_cast<std::size_t>(a)] = x[3 + a];
  t_prev_ = in.time;
  have_state_ = true;
  prev_double_ = ds;
  last_instance_ = inst.variables;
  out.status = MotionStatus::kOptimal;
  fallback_consecutive_ = 0;
  remember(out);
}

}  // namespace toro::cam
