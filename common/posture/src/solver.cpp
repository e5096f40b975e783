#include <toro/posture/solver.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

namespace toro::posture {
namespace {

// Per-iteration step bounds: keep every Gauss-Newton step inside the region where the linearisation
// is good (the trust region of a damped Newton method).
constexpr double kMaxPositionErrorPerStep = 0.05;  // [m]
constexpr double kMaxAngleErrorPerStep = 0.2;      // [rad]
constexpr double kMaxJointStep = 0.2;              // [rad] (infinity norm of the whole step)
constexpr double kBaseLinearWeight = 1e-3;         // base position nearly free: the tasks place it
constexpr double kConvergedStep = 1e-9;            // posture converged when |Δ|∞ is below this
constexpr double kStalledStep = 1e-14;             // no progress possible below this

Eigen::Matrix3d rotationFromRpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Rotation vector ω with exp([ω]×) = R (angle in [0, π]).
Eigen::Vector3d logRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Vector3d clampNorm(const Eigen::Vector3d& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Eigen::Vector3d(v * (max_norm / n)) : v;
}

struct ResolvedTasks {
  std::vector<int> foot_frames;
  std::vector<Eigen::Isometry3d> foot_targets;
  std::vector<int> hand_frames;
  Eigen::VectorXd q_nominal;  // nq: base at the origin with the nominal orientation
  Eigen::VectorXd weights;    // nv: posture weights
  Eigen::Matrix3d R_nominal;
};

ResolvedTasks resolve(const model::Model& m, const Scenario& s) {
  ResolvedTasks t;
  const auto frame = [&](const std::string& name, const std::string& key) {
    const int id = m.findFrame(name);
    if (id < 0) throw ScenarioError(s.source + ": " + key + ": frame '" + name + "' is not in the model");
    return id;
  };
  const auto joint = [&](const std::string& name, const std::string& key) {
    const int id = m.findJoint(name);
    if (id < 0) throw ScenarioError(s.source + ": " + key + ": joint '" + name + "' is not in the model");
    return id;
  };
  for (std::size_t i = 0; i < s.feet.size(); ++i) {
    const FootTarget& f = s.feet[i];
    t.foot_frames.push_back(frame(f.frame, "feet[" + std::to_string(i) + "].frame"));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(f.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = f.position;
    t.foot_targets.push_back(T);
  }
  for (std::size_t i = 0; i < s.hands.size(); ++i)
    t.hand_frames.push_back(frame(s.hands[i].frame, "hands[" + std::to_string(i) + "].frame"));

  t.R_nominal = rotationFromRpy(s.nominal_base_rpy);
  t.q_nominal = Eigen::VectorXd::Zero(m.nq);
  const Eigen::Quaterniond qn(t.R_nominal);
  t.q_nominal.segment<4>(3) << qn.x(), qn.y(), qn.z(), qn.w();
  for (const auto& [name, value] : s.nominal_joints)
    t.q_nominal(m.jointIdxQ(joint(name, "nominal joint"))) = value;

  t.weights = Eigen::VectorXd::Ones(m.nv);
  t.weights.head<3>().setConstant(kBaseLinearWeight);
  t.weights.segment<3>(3).setConstant(s.base_orientation_weight);
  for (const auto& [name, w] : s.joint_weights) t.weights(m.jointIdxV(joint(name, "nominal weight"))) = w;
  return t;
}

// Task stack at the current FK: errors e (m) and Jacobian J (m x nv); also the per-task residual norms.
struct TaskStack {
  Eigen::VectorXd e;
  Eigen::MatrixXd J;
  std::vector<TaskResidual> residuals;
};

void evaluateTasks(const model::Model& m, model::Data& d, const Scenario& s, const ResolvedTasks& t,
                   bool clip, TaskStack& out) {
  int rows = 6 * static_cast<int>(t.foot_frames.size()) + 3 * static_cast<int>(t.hand_frames.size());
  for (bool a : s.com_axes) rows += a ? 1 : 0;
  out.e.resize(rows);
  out.J.resize(rows, m.nv);
  out.residuals.clear();
  Eigen::MatrixXd Jf(6, m.nv);
  int r = 0;
  for (std::size_t i = 0; i < t.foot_frames.size(); ++i) {
    const Eigen::Isometry3d& X = model::framePose(m, d, t.foot_frames[i]);
    const Eigen::Vector3d ep = t.foot_targets[i].translation() - X.translation();
    // World-aligned angular error: exp([e_R]×) X.R = target.R.
    const Eigen::Vector3d er = logRotation(t.foot_targets[i].linear() * X.linear().transpose());
    out.residuals.push_back({s.feet[i].frame + " position", ep.norm(), false});
    out.residuals.push_back({s.feet[i].frame + " orientation", er.norm(), true});
    model::frameJacobian(m, d, t.foot_frames[i], Jf);
    out.e.segment<3>(r) = clip ? clampNorm(ep, kMaxPositionErrorPerStep) : ep;
    out.e.segment<3>(r + 3) = clip ? clampNorm(er, kMaxAngleErrorPerStep) : er;
    out.J.middleRows(r, 6) = Jf;
    r += 6;
  }
  model::centerOfMassJacobian(m, d);
  Eigen::Vector3d ec = s.com - d.com;
  double ec_norm2 = 0;
  for (int a = 0; a < 3; ++a) {
    if (!s.com_axes[static_cast<std::size_t>(a)]) ec(a) = 0;
    ec_norm2 += ec(a) * ec(a);
  }
  out.residuals.push_back({"com", std::sqrt(ec_norm2), false});
  const Eigen::Vector3d ecc = clip ? clampNorm(ec, kMaxPositionErrorPerStep) : ec;
  for (int a = 0; a < 3; ++a) {
    if (!s.com_axes[static_cast<std::size_t>(a)]) continue;
    out.e(r) = ecc(a);
    out.J.row(r) = d.Jcom.row(a);
    ++r;
  }
  for (std::size_t i = 0; i < t.hand_frames.size(); ++i) {
    const Eigen::Vector3d ep = s.hands[i].position - model::framePose(m, d, t.hand_frames[i]).translation();
    out.residuals.push_back({s.hands[i].frame + " position", ep.norm(), false});
    model::frameJacobian(m, d, t.hand_frames[i], Jf);
    out.e.segment<3>(r) = clip ? clampNorm(ep, kMaxPositionErrorPerStep) : ep;
    out.J.middleRows(r, 3) = Jf.topRows<3>();
    r += 3;
  }
}

// Posture direction d (nv) toward the nominal posture: base position free, base orientation and joints
// toward their nominal values.
Eigen::VectorXd postureDirection(const model::Model& m, const Eigen::VectorXd& q, const ResolvedTasks& t) {
  Eigen::VectorXd d = Eigen::VectorXd::Zero(m.nv);
  const Eigen::Quaterniond qb(q(6), q(3), q(4), q(5));
  d.segment<3>(3) =
      clampNorm(logRotation(t.R_nominal * qb.toRotationMatrix().transpose()), kMaxAngleErrorPerStep);
  for (int j = 0; j < m.njoints; ++j) {
    d(m.jointIdxV(j)) =
        std::clamp(t.q_nominal(m.jointIdxQ(j)) - q(m.jointIdxQ(j)), -kMaxJointStep, kMaxJointStep);
  }
  return d;
}

}  // namespace

Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

PostureSolver::PostureSolver(const model::Model& model) : model_(model) {
  if (model.base_type != model::BaseType::kFloating)
    throw ScenarioError("PostureSolver: the model '" + model.name + "' must have a floating base");
}

PostureSolution PostureSolver::solve(const Scenario& s) const {
  const model::Model& m = model_;
  const ResolvedTasks t = resolve(m, s);
  model::Data data(m);
  const double margin = s.solver.limit_margin;
  const auto lower = [&](int j) { return m.lower_position_limit(j) + margin; };
  const auto upper = [&](int j) { return m.upper_position_limit(j) - margin; };

  // Initial guess: the nominal posture (inside the limits), translated so the mean of the feet frames
  // sits on the mean of their targets.
  Eigen::VectorXd q = t.q_nominal;
  for (int j = 0; j < m.njoints; ++j) q(m.jointIdxQ(j)) = std::clamp(q(m.jointIdxQ(j)), lower(j), upper(j));
  if (!t.foot_frames.empty()) {
    model::forwardKinematics(m, data, q);
    Eigen::Vector3d mean_now = Eigen::Vector3d::Zero(), mean_target = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < t.foot_frames.size(); ++i) {
      mean_now += model::framePose(m, data, t.foot_frames[i]).translation();
      mean_target += t.foot_targets[i].translation();
    }
    q.head<3>() += (mean_target - mean_now) / static_cast<double>(t.foot_frames.size());
  }

  PostureSolution sol;
  TaskStack tasks;
  const int nv = m.nv;
  Eigen::VectorXd step(nv), fixed(nv), dfree(nv), winv(nv);
  std::vector<bool> clamped(static_cast<std::size_t>(m.njoints));
  int it = 0;
  for (; it < s.solver.max_iterations; ++it) {
    model::forwardKinematics(m, data, q);
    evaluateTasks(m, data, s, t, /*clip=*/true, tasks);
    const Eigen::VectorXd d = postureDirection(m, q, t);
    const int rows = static_cast<int>(tasks.e.size());

    std::fill(clamped.begin(), clamped.end(), false);
    fixed.setZero();
    // Clamping loop: at most one pass per joint, since every pass clamps at least one more joint.
    for (int pass = 0; pass <= m.njoints; ++pass) {
      for (int k = 0; k < nv; ++k) {
        const bool is_clamped = k >= m.baseNv() && clamped[static_cast<std::size_t>(k - m.baseNv())];
        winv(k) = is_clamped ? 0.0 : 1.0 / t.weights(k);
        dfree(k) = is_clamped ? 0.0 : d(k);
      }
      const Eigen::VectorXd base = fixed + dfree;
      if (rows > 0) {
        const Eigen::MatrixXd JW = tasks.J * winv.asDiagonal();
        Eigen::MatrixXd A = JW * tasks.J.transpose();
        A.diagonal().array() += s.solver.damping;
        const Eigen::VectorXd lambda = A.ldlt().solve(tasks.e - tasks.J * base);
        step = base + JW.transpose() * lambda;
      } else {
        step = base;
      }
      bool violated = false;
      for (int j = 0; j < m.njoints; ++j) {
        if (clamped[static_cast<std::size_t>(j)]) continue;
        const double qj = q(m.jointIdxQ(j));
        const double next = qj + step(m.jointIdxV(j));
        if (next > upper(j) + 1e-12 || next < lower(j) - 1e-12) {
          clamped[static_cast<std::size_t>(j)] = true;
          fixed(m.jointIdxV(j)) = std::clamp(next, lower(j), upper(j)) - qj;
          violated = true;
        }
      }
      if (!violated) break;
    }
    double worst = 0;
    for (const TaskResidual& r : tasks.residuals) worst = std::max(worst, r.value);
    const double step_inf = step.lpNorm<Eigen::Infinity>();
    if (step_inf > kMaxJointStep) step *= kMaxJointStep / step_inf;
    model::integrate(m, q, step, 1.0, q);
    model::normalizeConfiguration(m, q);
    for (int j = 0; j < m.njoints; ++j) q(m.jointIdxQ(j)) = std::clamp(q(m.jointIdxQ(j)), lower(j), upper(j));
    // Done when the tasks hold and the posture has settled, or when no progress is possible (stalled
    // against limits or a singularity: the residuals then say how far the solution is).
    if ((step_inf < kConvergedStep && worst < s.solver.tolerance) || step_inf < kStalledStep) {
      ++it;
      break;
    }
  }

  model::forwardKinematics(m, data, q);
  evaluateTasks(m, data, s, t, /*clip=*/false, tasks);
  sol.q = q;
  sol.iterations = it;
  sol.residuals = tasks.residuals;
  for (const TaskResidual& r : sol.residuals) {
    double& worst = r.angular ? sol.max_orientation_residual : sol.max_position_residual;
    worst = std::max(worst, r.value);
  }
  sol.converged = std::max(sol.max_position_residual, sol.max_orientation_residual) < s.solver.tolerance;
  sol.com = model::centerOfMass(m, data);
  sol.min_limit_distance = std::numeric_limits<double>::infinity();
  for (int j = 0; j < m.njoints; ++j) {
    const double qj = q(m.jointIdxQ(j));
    sol.min_limit_distance =
        std::min({sol.min_limit_distance, qj - m.lower_position_limit(j), m.upper_position_limit(j) - qj});
  }
  sol.asymmetry = mirrorAsymmetry(m, q);
  return sol;
}

namespace {
// The l_ twin of an r_ name, or "" when the name is not an r_ one.
std::string leftTwin(const std::string& name) {
  return name.rfind("r_", 0) == 0 ? "l_" + name.substr(2) : std::string();
}
bool isLeft(const std::string& name) {
  return name.rfind("l_", 0) == 0;
}
}  // namespace

MirrorAsymmetry mirrorAsymmetry(const model::Model& model, const Eigen::VectorXd& q) {
  MirrorAsymmetry a;
  const Eigen::Quaterniond qb(q(6), q(3), q(4), q(5));
  const Eigen::Vector3d rpy = rollPitchYaw(qb.normalized().toRotationMatrix());
  auto consider = [&a](double v, std::string where) {
    if (std::abs(v) > a.value) {
      a.value = std::abs(v);
      a.where = std::move(where);
    }
  };
  consider(rpy.x(), "pelvis roll");
  consider(rpy.z(), "pelvis yaw");
  for (int j = 0; j < model.njoints; ++j) {
    const std::string& name = model.joint_names[static_cast<std::size_t>(j)];
    const std::string left = leftTwin(name);
    const int twin = left.empty() ? -1 : model.findJoint(left);
    if (twin < 0) continue;
    consider(q(model.jointIdxQ(j)) - q(model.jointIdxQ(twin)), name + " / " + left);
  }
  return a;
}

bool mirrorSymmetric(const Scenario& s) {
  constexpr double kTol = 1e-9;
  const auto mirrored = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::abs(a.x() - b.x()) <= kTol && std::abs(a.y() + b.y()) <= kTol &&
           std::abs(a.z() - b.z()) <= kTol;
  };
  // Each r_ target has its l_ twin mirrored, each l_ target is some r_ target's twin, no other targets.
  auto targetsMirrored = [&](const auto& targets, auto&& same_heading) {
    std::size_t lefts = 0, rights = 0;
    for (const auto& t : targets) {
      if (isLeft(t.frame)) {
        ++lefts;
        continue;
      }
      const std::string twin = leftTwin(t.frame);
      if (twin.empty()) return false;
      ++rights;
      const auto it =
          std::find_if(targets.begin(), targets.end(), [&](const auto& o) { return o.frame == twin; });
      if (it == targets.end() || !mirrored(t.position, it->position) || !same_heading(t, *it)) return false;
    }
    return lefts == rights;
  };
  if (!targetsMirrored(
          s.feet, [&](const FootTarget& r, const FootTarget& l) { return std::abs(r.yaw + l.yaw) <= kTol; }))
    return false;
  if (!targetsMirrored(s.hands, [](const PointTarget&, const PointTarget&) { return true; })) return false;
  if (s.com_axes[1] && std::abs(s.com.y()) > kTol) return false;
  if (std::abs(s.nominal_base_rpy.x()) > kTol || std::abs(s.nominal_base_rpy.z()) > kTol) return false;
  // Joint values and weights: every r_ entry's l_ twin has the same (a missing twin is the default).
  auto pairsEqual = [](const std::vector<std::pair<std::string, double>>& entries, double fallback) {
    auto value = [&](const std::string& name) {
      for (const auto& [n, v] : entries)
        if (n == name) return v;
      return fallback;
    };
    for (const auto& [n, v] : entries) {
      const std::string twin = isLeft(n) ? "r_" + n.substr(2) : leftTwin(n);
      if (!twin.empty() && std::abs(v - value(twin)) > kTol) return false;
    }
    return true;
  };
  return pairsEqual(s.nominal_joints, 0.0) && pairsEqual(s.joint_weights, 1.0);
}

double comHeightAboveSoles(const model::Model& model, const Eigen::VectorXd& q) {
  const int r = model.findFrame("r_sole");
  const int l = model.findFrame("l_sole");
  if (r < 0 || l < 0) throw ScenarioError("model '" + model.name + "' has no r_sole / l_sole frames");
  model::Data data(model);
  model::forwardKinematics(model, data, q);
  const double sole_z = 0.5 * (model::framePose(model, data, r).translation().z() +
                               model::framePose(model, data, l).translation().z());
  return model::centerOfMass(model, data).z() - sole_z;
}

}  // namespace toro::posture
