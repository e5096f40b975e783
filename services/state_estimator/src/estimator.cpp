#include "toro/state_estimator/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "toro/core/enum_table.hpp"

namespace toro::estimation {
namespace {

constexpr double kQuatNormTolerance = 1e-3;
constexpr double kImuOffsetTolerance = 1e-3;  // [m] IMU lever arm the filter may ignore

Eigen::Vector3d toEigen(const Vec3& v) noexcept {
  return {v.x, v.y, v.z};
}
Vec3 toVec3(const Eigen::Vector3d& v) noexcept {
  return {v.x(), v.y(), v.z()};
}
bool finite(const Vec3& v) noexcept {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const Quat& q) noexcept {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}
bool unitQuaternion(const Quat& q) noexcept {
  if (!finite(q)) return false;
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return std::abs(n - 1.0) <= kQuatNormTolerance;
}
Eigen::Matrix3d rotation(const Quat& q) noexcept {
  return Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
}
Quat toQuat(const Eigen::Matrix3d& R) noexcept {
  const Eigen::Quaterniond e(R);
  return {e.x(), e.y(), e.z(), e.w()};
}
void setBaseOrientation(Eigen::VectorXd& q, const Eigen::Matrix3d& R) noexcept {
  const Eigen::Quaterniond e(R);
  q[3] = e.x();
  q[4] = e.y();
  q[5] = e.z();
  q[6] = e.w();
}

}  // namespace

const char* toString(InputFault f) noexcept {
  return core::enumEntry<InputFault::kTruth>(
      f,
      {"none", "joint count differs from the model", "non-finite joint position", "non-finite joint velocity",
       "IMU orientation not a finite unit quaternion", "non-finite IMU angular velocity",
       "non-finite IMU acceleration", "non-finite contact force", "non-finite or non-unit ground truth"},
      "unknown");
}

StateEstimator::StateEstimator(const model::Model& model, const EstimatorConfig& config)
    : model_(model), data_(model_), config_(config), observer_(config.observer_kd, config.observer_kp) {
  if (model_.base_type != model::BaseType::kFloating) {
    throw std::invalid_argument("StateEstimator: the model '" + model_.name + "' must have a floating base");
  }
  if (model_.njoints != static_cast<int>(kNumJoints)) {
    throw std::invalid_argument("StateEstimator: the model has " + std::to_string(model_.njoints) +
                                " joints, the robot layout " + std::to_string(kNumJoints));
  }
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (model_.joint_names[j] != kJointNames[j]) {
      throw std::invalid_argument("StateEstimator: model joint " + std::to_string(j) + " is '" +
                                  model_.joint_names[j] + "', the robot layout expects '" +
                                  std::string(kJointNames[j]) + "'");
    }
  }
  frame_sole_[0] = model_.frameId("r_sole");  // throws naming a missing frame
  frame_sole_[1] = model_.frameId("l_sole");
  for (std::size_t c = 0; c < kNumContacts; ++c)
    frame_contact_[c] = model_.frameId(std::string(kContactFrameNames[c]));
  const model::Frame& imu = model_.frames[static_cast<std::size_t>(model_.frameId("imu"))];
  // The IMU pose in the base frame: compose the frame placement with its body's pose at the neutral q.
  Eigen::VectorXd q0 = model::neutral(model_);
  model::forwardKinematics(model_, data_, q0);
  const Eigen::Isometry3d base_imu =
      data_.body_pose[0].inverse() * data_.frame_pose[static_cast<std::size_t>(model_.frameId("imu"))];
  if (imu.body != 0) {
    throw std::invalid_argument(
        "StateEstimator: the imu frame must be attached to the base body (it is on '" +
        model_.body_names[static_cast<std::size_t>(imu.body)] + "')");
  }
  if (base_imu.translation().norm() > kImuOffsetTolerance) {
    throw std::invalid_argument("StateEstimator: the imu frame is " +
                                std::to_string(base_imu.translation().norm()) +
                                " m from the base origin; the lever arm is not modelled (tolerance 1 mm)");
  }
  R_base_imu_ = base_imu.linear();
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const auto& h = config_.contacts[c];
    if (!(h.off_force >= 0.0) || !(h.on_force > h.off_force)) {
      throw std::invalid_argument("StateEstimator: contact " + std::string(kContactNames[c]) +
                                  ": hysteresis needs on_force > off_force >= 0");
    }
  }
  if (!(config_.observer_kd > 0) || !(config_.observer_kp > 0) || !(config_.base_position_gain > 0) ||
      !(config_.base_velocity_gain > 0) || !(config_.period > 0) ||
      !(config_.max_time_step >= config_.period) || !(config_.com_height >= 0) ||
      !(config_.min_foot_weight > 0)) {
    throw std::invalid_argument("StateEstimator: configuration from " + config_.source + " out of range");
  }
  q_ = Eigen::VectorXd::Zero(model_.nq);
  v_ = Eigen::VectorXd::Zero(model_.nv);
  q_[6] = 1.0;
}

bool StateEstimator::checkInput(const SensorFrame& in, EstimateFrame& out) const noexcept {
  InputFault fault = InputFault::kNone;
  std::size_t index = 0;
  if (in.num_joints != static_cast<std::size_t>(model_.njoints)) {
    fault = InputFault::kJointCount;
    index = in.num_joints;
  }
  for (std::size_t j = 0; fault == InputFault::kNone && j < kNumJoints; ++j) {
    if (!std::isfinite(in.q[j])) {
      fault = InputFault::kJointPosition;
      index = j;
    } else if (!std::isfinite(in.qd[j])) {
      fault = InputFault::kJointVelocity;
      index = j;
    }
  }
  if (fault == InputFault::kNone && !unitQuaternion(in.imu_orientation)) fault = InputFault::kImuOrientation;
  if (fault == InputFault::kNone && !finite(in.imu_angular_velocity)) fault = InputFault::kImuAngularVelocity;
  if (fault == InputFault::kNone && !finite(in.imu_linear_acceleration)) fault = InputFault::kImuAcceleration;
  for (std::size_t c = 0; fault == InputFault::kNone && c < kNumContacts; ++c) {
    if (!finite(in.contact_force[c]) || !finite(in.contact_torque[c])) {
      fault = InputFault::kContactForce;
      index = c;
    }
  }
  if (fault == InputFault::kNone) return true;
  out = last_;
  out.time = in.time;
  out.valid = false;
  out.fault = fault;
  out.fault_index = index;
  return false;
}

void StateEstimator::updateContacts(const SensorFrame& in) noexcept {
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const double fn = in.contact_force[c].z;
    if (contact_[c] && fn < config_.contacts[c].off_force) contact_[c] = false;
    if (!contact_[c] && fn > config_.contacts[c].on_force) contact_[c] = true;
  }
}

double StateEstimator::timeStep(double time) noexcept {
  double dt = config_.period;
  if (have_time_) {
    const double d = time - last_time_;
    if (d > 0.0 && d <= config_.max_time_step) dt = d;
  }
  have_time_ = true;
  last_time_ = time;
  return dt;
}

void StateEstimator::copyCommon(const SensorFrame& in, EstimateFrame& out) const noexcept {
  out.time = in.time;
  out.num_joints = in.num_joints;
  out.q = in.q;
  out.qd = in.qd;
  out.contact = contact_;
  out.soles_in_contact = static_cast<int>(contact_[0]) + static_cast<int>(contact_[1]);
  out.fault = InputFault::kNone;
  out.fault_index = 0;
}

void StateEstimator::step(const SensorFrame& in, const CoMForceFeedback& com_force,
                          EstimateFrame& out) noexcept {
  if (!checkInput(in, out)) return;
  const double dt = timeStep(in.time);
  updateContacts(in);
  copyCommon(in, out);
  out.source = EstimateSource::kEstimated;
  const int n = model_.njoints;
  const Eigen::Matrix3d R_imu = rotation(in.imu_orientation);
  const Eigen::Vector3d f_imu = toEigen(in.imu_linear_acceleration);
  const Eigen::Vector3d w_imu = toEigen(in.imu_angular_velocity);
  for (int j = 0; j < n; ++j) {
    q_[7 + j] = in.q[static_cast<std::size_t>(j)];
    v_[6 + j] = in.qd[static_cast<std::size_t>(j)];
  }
  SoleKinematics k;
  soleKinematics(R_imu, w_imu, k);
  // eq. (23) from the measured contact wrenches (config observer_acceleration): the sensors' forces,
  // turned to the world by this tick's kinematics (base orientation from the IMU, joint angles).
  const bool from_sensors =
      config_.observer_acceleration == EstimatorConfig::ComAcceleration::kContactSensors;
  CoMForceFeedback measured_force;
  if (from_sensors) {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    for (std::size_t c = 0; c < kNumContacts; ++c)
      f += data_.frame_pose[static_cast<std::size_t>(frame_contact_[c])].linear() *
           toEigen(in.contact_force[c]);
    measured_force = CoMForceFeedback{true, toVec3(f)};
  }

  const std::array<double, 2> weight = {std::max(in.contact_force[0].z, config_.min_foot_weight),
                                        std::max(in.contact_force[1].z, config_.min_foot_weight)};
  bool initialised_now = false;
  if (!initialised_) {
    if (!(contact_[0] && contact_[1])) {
      out.base_orientation = toQuat(k.R_b);
      out.base_angular_velocity = toVec3(k.omega);
      out.valid = false;
      last_ = out;
      return;
    }
    initialiseOnFeet(R_imu, w_imu, weight, k);
    initialised_now = true;
  }

  // A sole that touches down now is anchored after this tick's filter update (step 5) and is not yet
  // part of the kinematic average; the soles anchored before carry the estimate.
  std::array<bool, 2> touchdown{};
  for (std::size_t i = 0; i < 2; ++i) {
    touchdown[i] = contact_[i] && !sole_was_in_contact_[i] && !initialised_now;
    sole_was_in_contact_[i] = contact_[i];
  }
  Eigen::Vector3d p_kin = Eigen::Vector3d::Zero(), v_kin = Eigen::Vector3d::Zero();
  const bool have_kin = legKinematics(in, weight, k, touchdown, p_kin, v_kin);

  // Complementary filter (step 7); the initialisation tick already holds the kinematic state.
  if (!initialised_now) filterBase(dt, k, f_imu, have_kin, p_kin, v_kin);
  for (std::size_t i = 0; i < 2; ++i) {
    if (touchdown[i]) {
      anchor_[i] = p_ + k.d[i];
      anchor_R_[i] = k.R_sole[i];
    }
  }

  // CoM and CAM (step 8), from the same kinematics (base at the origin, zero base linear velocity).
  model::computeCentroidalMapTimeVariation(model_, data_);
  const Eigen::Vector3d x_meas = p_ + data_.com;
  const Eigen::Vector3d xd_meas = v_base_ + data_.com_velocity;
  const Eigen::Vector3d xdd_est =
      observeCom(dt, from_sensors ? measured_force : com_force, initialised_now, x_meas, xd_meas, out);

  // DCM and VRP (§II-D) (step 10).
  const Eigen::Vector3d& x_c = observer_.position();
  out.base_orientation = toQuat(k.R_b);
  out.base_angular_velocity = toVec3(k.omega);
  out.base_position = toVec3(p_);
  out.base_linear_velocity = toVec3(v_base_);
  out.base_position_kinematic = toVec3(have_kin ? p_kin : p_);
  out.base_velocity_kinematic = toVec3(have_kin ? v_kin : v_base_);
  out.com = toVec3(x_c);
  out.com_velocity = toVec3(observer_.velocity());
  out.com_acceleration = toVec3(xdd_est);
  out.com_measured = toVec3(x_meas);
  out.com_velocity_measured = toVec3(xd_meas);
  out.dcm = toVec3(divergentComponentOfMotion(x_c, observer_.velocity(), b_));
  out.vrp = toVec3(virtualRepellentPoint(x_c, xdd_est, b_));
  out.dcm_time_constant = b_;
  out.cam = toVec3(data_.hg.tail<3>());
  out.valid = true;
  last_ = out;
}

void StateEstimator::soleKinematics(const Eigen::Matrix3d& R_imu, const Eigen::Vector3d& w_imu,
                                    SoleKinematics& k) noexcept {
  // Kinematics with the base origin held at the world origin (step 3 of the file comment). Run twice on
  // the initialisation tick when the world yaw is re-aligned to the feet.
  k.R_world_imu = R_yaw_ * R_imu;
  k.R_b = k.R_world_imu * R_base_imu_.transpose();
  k.omega = k.R_world_imu * w_imu;
  q_.head<3>().setZero();
  setBaseOrientation(q_, k.R_b);
  v_.head<3>().setZero();
  v_.segment<3>(3) = k.omega;
  model::forwardKinematics(model_, data_, q_, v_);
  for (std::size_t i = 0; i < 2; ++i) {
    k.d[i] = data_.frame_pose[static_cast<std::size_t>(frame_sole_[i])].translation();
    k.R_sole[i] = data_.frame_pose[static_cast<std::size_t>(frame_sole_[i])].linear();
    const model::Vector6d twist = model::frameVelocity(model_, data_, frame_sole_[i]);
    k.dd[i] = twist.head<3>();
    k.w_sole[i] = twist.tail<3>();
  }
}

void StateEstimator::initialiseOnFeet(const Eigen::Matrix3d& R_imu, const Eigen::Vector3d& w_imu,
                                      const std::array<double, 2>& weight, SoleKinematics& k) noexcept {
  if (config_.align_yaw_to_feet) {
    // Mean heading of the two soles' x axes; the world is turned so that it becomes 0 (x forward).
    double s = 0, c = 0;
    for (std::size_t i = 0; i < 2; ++i) {
      const double psi = std::atan2(k.R_sole[i](1, 0), k.R_sole[i](0, 0));
      s += std::sin(psi);
      c += std::cos(psi);
    }
    R_yaw_ = Eigen::AngleAxisd(-std::atan2(s, c), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    soleKinematics(R_imu, w_imu, k);
  }
  // {I}: origin midway between the sole centres, the soles' mean height 0 (step 4).
  p_ = -0.5 * (k.d[0] + k.d[1]);
  v_base_ = -(weight[0] * k.dd[0] + weight[1] * k.dd[1]) / (weight[0] + weight[1]);
  for (std::size_t i = 0; i < 2; ++i) {
    anchor_[i] = p_ + k.d[i];
    anchor_R_[i] = k.R_sole[i];
  }
  initialised_ = true;
}

bool StateEstimator::legKinematics(const SensorFrame& in, const std::array<double, 2>& weight,
                                   const SoleKinematics& k, const std::array<bool, 2>& touchdown,
                                   Eigen::Vector3d& p_kin, Eigen::Vector3d& v_kin) const noexcept {
  // Leg kinematics of the soles in contact (step 6).
  double w_sum = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    if (!contact_[i] || touchdown[i]) continue;
    // Centre of pressure in the sole frame (torque about the frame origin on the sole surface).
    const Vec3& f = in.contact_force[i];
    const Vec3& tau = in.contact_torque[i];
    Eigen::Vector3d cop = Eigen::Vector3d::Zero();
    if (f.z > config_.min_foot_weight) {
      cop.x() = std::clamp(-tau.y / f.z, -config_.sole_half_length, config_.sole_half_length);
      cop.y() = std::clamp(tau.x / f.z, -config_.sole_half_width, config_.sole_half_width);
    }
    const Eigen::Vector3d r_cop = k.R_sole[i] * cop;
    p_kin += weight[i] * (anchor_[i] + anchor_R_[i] * cop - k.d[i] - r_cop);
    v_kin -= weight[i] * (k.dd[i] + k.w_sole[i].cross(r_cop));
    w_sum += weight[i];
  }
  const bool have_kin = w_sum > 0;
  if (have_kin) {
    p_kin /= w_sum;
    v_kin /= w_sum;
  }
  return have_kin;
}

void StateEstimator::filterBase(double dt, const SoleKinematics& k, const Eigen::Vector3d& f_imu,
                                bool have_kin, const Eigen::Vector3d& p_kin,
                                const Eigen::Vector3d& v_kin) noexcept {
  const Eigen::Vector3d g = model_.gravity;
  const Eigen::Vector3d a =
      config_.use_imu_acceleration ? Eigen::Vector3d(k.R_world_imu * f_imu + g) : Eigen::Vector3d::Zero();
  Eigen::Vector3d v_new = v_base_ + dt * a;
  if (have_kin) v_new += dt * config_.base_velocity_gain * (v_kin - v_base_);
  Eigen::Vector3d p_new = p_ + dt * 0.5 * (v_base_ + v_new);
  if (have_kin) p_new += dt * config_.base_position_gain * (p_kin - p_);
  p_ = p_new;
  v_base_ = v_new;
}

Eigen::Vector3d StateEstimator::observeCom(double dt, const CoMForceFeedback& com_force, bool initialised_now,
                                           const Eigen::Vector3d& x_meas, const Eigen::Vector3d& xd_meas,
                                           EstimateFrame& out) noexcept {
  // CoM observer eq. (23)-(24) (step 9).
  const Eigen::Vector3d g = model_.gravity;
  Eigen::Vector3d xdd_est = Eigen::Vector3d::Zero();
  out.com_force_used = false;
  if (com_force.available && finite(com_force.force)) {
    xdd_est = toEigen(com_force.force) / model_.total_mass + g;
    out.com_force_used = true;
  }
  if (initialised_now) {
    const double dz =
        config_.com_height > 0 ? config_.com_height : x_meas.z() - 0.5 * (anchor_[0].z() + anchor_[1].z());
    b_ = dcmTimeConstant(std::max(dz, 1e-3), g.norm());
    observer_.reset(x_meas, xd_meas);
  } else {
    observer_.update(x_meas, xd_meas, xdd_est, dt);
  }
  return xdd_est;
}

void StateEstimator::stepFromTruth(const SensorFrame& in, const TruthFrame& truth,
                                   EstimateFrame& out) noexcept {
  if (!checkInput(in, out)) return;
  bool truth_ok = finite(truth.base_position) && unitQuaternion(truth.base_orientation) &&
                  finite(truth.base_linear_velocity) && finite(truth.base_angular_velocity) &&
                  finite(truth.com) && finite(truth.com_velocity) && finite(truth.external_force);
  for (const auto& f : truth.contact_force_world) truth_ok = truth_ok && finite(f);
  if (!truth_ok) {
    out = last_;
    out.time = in.time;
    out.valid = false;
    out.fault = InputFault::kTruth;
    out.fault_index = 0;
    return;
  }
  (void)timeStep(in.time);
  updateContacts(in);
  copyCommon(in, out);
  out.source = EstimateSource::kTruth;
  const int n = model_.njoints;
  const Eigen::Matrix3d R_b = rotation(truth.base_orientation);
  q_.head<3>() = toEigen(truth.base_position);
  setBaseOrientation(q_, R_b);
  v_.head<3>() = toEigen(truth.base_linear_velocity);
  v_.segment<3>(3) = toEigen(truth.base_angular_velocity);
  for (int j = 0; j < n; ++j) {
    q_[7 + j] = in.q[static_cast<std::size_t>(j)];
    v_[6 + j] = in.qd[static_cast<std::size_t>(j)];
  }
  model::forwardKinematics(model_, data_, q_, v_);
  model::computeCentroidalMapTimeVariation(model_, data_);

  const Eigen::Vector3d g = model_.gravity;
  const Eigen::Vector3d x_c = toEigen(truth.com), xd_c = toEigen(truth.com_velocity);
  Eigen::Vector3d f = toEigen(truth.external_force);
  for (const auto& fc : truth.contact_force_world) f += toEigen(fc);
  const Eigen::Vector3d xdd_c = f / model_.total_mass + g;

  if (!initialised_ && contact_[0] && contact_[1]) {
    for (std::size_t i = 0; i < 2; ++i) {
      anchor_[i] = data_.frame_pose[static_cast<std::size_t>(frame_sole_[i])].translation();
    }
    const double dz =
        config_.com_height > 0 ? config_.com_height : x_c.z() - 0.5 * (anchor_[0].z() + anchor_[1].z());
    b_ = dcmTimeConstant(std::max(dz, 1e-3), g.norm());
    initialised_ = true;
  }
  for (std::size_t i = 0; i < 2; ++i) sole_was_in_contact_[i] = contact_[i];
  p_ = toEigen(truth.base_position);
  v_base_ = toEigen(truth.base_linear_velocity);
  observer_.reset(x_c, xd_c);  // kept on the truth so that nothing jumps if the estimator is compared

  out.base_orientation = toQuat(R_b);
  out.base_angular_velocity = truth.base_angular_velocity;
  out.base_position = truth.base_position;
  out.base_linear_velocity = truth.base_linear_velocity;
  out.base_position_kinematic = truth.base_position;
  out.base_velocity_kinematic = truth.base_linear_velocity;
  out.com = truth.com;
  out.com_velocity = truth.com_velocity;
  out.com_acceleration = toVec3(xdd_c);
  out.com_measured = truth.com;
  out.com_velocity_measured = truth.com_velocity;
  out.com_force_used = false;
  out.dcm_time_constant = b_;
  out.dcm = toVec3(divergentComponentOfMotion(x_c, xd_c, b_));
  out.vrp = toVec3(virtualRepellentPoint(x_c, xdd_c, b_));
  out.cam = toVec3(data_.hg.tail<3>());
  out.valid = initialised_;
  last_ = out;
}

void estimateFromTruth(StateEstimator& estimator, const SensorFrame& frame, const TruthFrame* truth,
                       bool truth_of_tick, EstimateFrame& out) noexcept {
  if (truth == nullptr) {
    out = EstimateFrame{};
    out.time = frame.time;
    return;
  }
  estimator.stepFromTruth(frame, *truth, out);
  if (!truth_of_tick) out.valid = false;
}

}  // namespace toro::estimation
