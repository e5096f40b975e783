#include "toro/sim/placeholder_plant.hpp"

#include <algorithm>
#include <stdexcept>

namespace toro::sim {

PlaceholderJointPlant::PlaceholderJointPlant(const Config& config)
    : config_(config),
      effort_limits_(kNumJoints, config.effort_limit),
      q_(kNumJoints, 0.0),
      qd_(kNumJoints, 0.0),
      tau_(kNumJoints, 0.0) {
  if (!(config.period > 0.0) || !(config.inertia > 0.0) || config.viscous < 0.0 || !(config.effort_limit > 0.0)) {
    throw std::invalid_argument("PlaceholderJointPlant: period, inertia and effort_limit must be > 0, viscous >= 0");
  }
}

void PlaceholderJointPlant::step(std::span<const double> torque) noexcept {
  const double dt = config_.period;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    tau_[i] = torque[i];
    const double qdd = (torque[i] - config_.viscous * qd_[i]) / config_.inertia;
    qd_[i] += dt * qdd;
    q_[i] += dt * qd_[i];
  }
  time_ += dt;
}

void PlaceholderJointPlant::read(SensorReadout& out) const noexcept {
  std::copy(q_.begin(), q_.end(), out.joint_position.begin());
  std::copy(qd_.begin(), qd_.end(), out.joint_velocity.begin());
  std::copy(tau_.begin(), tau_.end(), out.joint_torque.begin());
  out.imu_orientation = Quat{};
  out.imu_angular_velocity = Vec3{};
  out.imu_linear_acceleration = Vec3{0.0, 0.0, 9.81};  // a resting IMU measures +g
  out.in_contact.fill(false);
  out.contact_wrench.fill(WrenchReading{});
}

std::string PlaceholderJointPlant::describe() const {
  return "PLACEHOLDER plant (independent unit-inertia joints, no Bullet, no contacts): exercises the DDS chain "
         "only";
}

void PlaceholderJointPlant::setState(std::span<const double> q, std::span<const double> qd) {
  if (q.size() != kNumJoints || qd.size() != kNumJoints) {
    throw std::invalid_argument("PlaceholderJointPlant::setState: expected 27 positions and velocities");
  }
  std::copy(q.begin(), q.end(), q_.begin());
  std::copy(qd.begin(), qd.end(), qd_.begin());
}

}  // namespace toro::sim
