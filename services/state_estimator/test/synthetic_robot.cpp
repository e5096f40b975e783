#include "synthetic_robot.hpp"

#include <stdexcept>
#include <string>

#include "toro/posture/scenario.hpp"
#include "toro/posture/solver.hpp"

namespace toro::estimation::testing {
namespace {

constexpr int kLegJoints = 6;  // r leg: joints 0..5, l leg: 6..11 (kJointNames order)

Eigen::Vector3d rotationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(target * R.transpose());
  return aa.angle() * aa.axis();
}

}  // namespace

SyntheticRobot::SyntheticRobot(const model::Model& model) : model_(model), data_(model) {
  const posture::PostureSolution s = posture::PostureSolver(model).solve(posture::standingScenario());
  if (!s.converged) throw std::runtime_error("SyntheticRobot: the standing posture did not converge");
  q_stand_ = s.q;
  q_ = s.q;
  v_ = Eigen::VectorXd::Zero(model.nv);
  sole_frame_[0] = model.frameId("r_sole");
  sole_frame_[1] = model.frameId("l_sole");
  model::forwardKinematics(model_, data_, q_);
  for (int i = 0; i < 2; ++i)
    sole_target_[static_cast<std::size_t>(i)] = data_.frame_pose[static_cast<std::size_t>(sole_frame_[i])];
}

void SyntheticRobot::set(const BaseMotion& m) {
  const Eigen::Quaterniond q0(q_stand_[6], q_stand_[3], q_stand_[4], q_stand_[5]);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(m.pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * q0.toRotationMatrix();
  const Eigen::Quaterniond qr(R);
  q_.head<3>() = m.p;
  q_.segment<4>(3) << qr.x(), qr.y(), qr.z(), qr.w();
  Eigen::MatrixXd J(6, model_.nv);
  for (int leg = 0; leg < 2; ++leg) {
    if (!tracked_[static_cast<std::size_t>(leg)]) continue;
    const int frame = sole_frame_[leg];
    const Eigen::Isometry3d& target = sole_target_[static_cast<std::size_t>(leg)];
    bool converged = false;
    for (int it = 0; it < 50 && !converged; ++it) {
      model::forwardKinematics(model_, data_, q_);
      const Eigen::Isometry3d& X = data_.frame_pose[static_cast<std::size_t>(frame)];
      Eigen::Matrix<double, 6, 1> e;
      e << target.translation() - X.translation(), rotationError(target.linear(), X.linear());
      if (e.norm() < 1e-13) {
        converged = true;
        break;
      }
      model::frameJacobian(model_, data_, frame, J);
      const Eigen::Matrix<double, 6, 6> Jl = J.block<6, 6>(0, 6 + kLegJoints * leg);
      q_.segment<kLegJoints>(7 + kLegJoints * leg) += Jl.partialPivLu().solve(e);
    }
    if (!converged)
      throw std::runtime_error("SyntheticRobot: leg " + std::to_string(leg) + " IK did not converge");
  }
  // Velocities: base twist, and per tracked leg q̇_leg such that the sole stands still.
  v_.setZero();
  v_.head<3>() = m.pd;
  v_.segment<3>(3) = Eigen::Vector3d::UnitY() * m.pitch_rate;
  model::forwardKinematics(model_, data_, q_);
  for (int leg = 0; leg < 2; ++leg) {
    if (!tracked_[static_cast<std::size_t>(leg)]) continue;
    model::frameJacobian(model_, data_, sole_frame_[leg], J);
    const Eigen::Matrix<double, 6, 6> Jl = J.block<6, 6>(0, 6 + kLegJoints * leg);
    const Eigen::Matrix<double, 6, 1> base_part = J.leftCols<6>() * v_.head<6>();
    v_.segment<kLegJoints>(6 + kLegJoints * leg) =
        Jl.partialPivLu().solve(sole_twist_[static_cast<std::size_t>(leg)] - base_part);
  }
  pdd_ = m.pdd;
}

void SyntheticRobot::yawWhole(double yaw) {
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Quaterniond qb(q_[6], q_[3], q_[4], q_[5]);
  const Eigen::Quaterniond qn(Rz * qb.toRotationMatrix());
  q_.head<3>() = Rz * q_.head<3>().eval();
  q_.segment<4>(3) << qn.x(), qn.y(), qn.z(), qn.w();
  v_.head<3>() = Rz * v_.head<3>().eval();
  v_.segment<3>(3) = Rz * v_.segment<3>(3).eval();
  pdd_ = Rz * pdd_;
}

SensorFrame SyntheticRobot::sensors(double time, const std::array<double, 4>& normal_force) const {
  SensorFrame f;
  f.time = time;
  f.num_joints = static_cast<std::size_t>(model_.njoints);
  for (int j = 0; j < model_.njoints; ++j) {
    f.q[static_cast<std::size_t>(j)] = q_[7 + j];
    f.qd[static_cast<std::size_t>(j)] = v_[6 + j];
  }
  const Eigen::Quaterniond qb(q_[6], q_[3], q_[4], q_[5]);
  const Eigen::Matrix3d R = qb.toRotationMatrix();  // the imu frame is the base frame (toro.urdf)
  f.imu_orientation = {qb.x(), qb.y(), qb.z(), qb.w()};
  const Eigen::Vector3d w = R.transpose() * v_.segment<3>(3);
  const Eigen::Vector3d a = R.transpose() * (pdd_ - model_.gravity);
  f.imu_angular_velocity = {w.x(), w.y(), w.z()};
  f.imu_linear_acceleration = {a.x(), a.y(), a.z()};
  for (std::size_t c = 0; c < 4; ++c) f.contact_force[c] = {0.0, 0.0, normal_force[c]};
  for (std::size_t c = 0; c < 2; ++c) {  // torque about the sole origin of a normal force at the CoP
    f.contact_torque[c] = {sole_cop_[c].y() * normal_force[c], -sole_cop_[c].x() * normal_force[c], 0.0};
  }
  return f;
}

Eigen::Vector3d SyntheticRobot::com() const {
  model::forwardKinematics(model_, data_, q_, v_);
  return model::centerOfMass(model_, data_);
}

Eigen::Vector3d SyntheticRobot::comVelocity() const {
  model::forwardKinematics(model_, data_, q_, v_);
  model::centerOfMass(model_, data_);
  return data_.com_velocity;
}

Eigen::Vector3d SyntheticRobot::solePosition(int i) const {
  model::forwardKinematics(model_, data_, q_);
  return data_.frame_pose[static_cast<std::size_t>(sole_frame_[i])].translation();
}

TruthFrame SyntheticRobot::truth() const {
  TruthFrame t;
  const Eigen::Vector3d c = com(), cd = comVelocity();
  t.base_position = {q_[0], q_[1], q_[2]};
  t.base_orientation = {q_[3], q_[4], q_[5], q_[6]};
  t.base_linear_velocity = {v_[0], v_[1], v_[2]};
  t.base_angular_velocity = {v_[3], v_[4], v_[5]};
  t.com = {c.x(), c.y(), c.z()};
  t.com_velocity = {cd.x(), cd.y(), cd.z()};
  return t;
}

}  // namespace toro::estimation::testing
