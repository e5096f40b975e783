#include "toro/state_estimator/estimator.hpp"

#include <stdexcept>

namespace toro::estimation {

StateEstimator::StateEstimator(const Config& config) : config_(config) {
  for (const auto& c : config.contacts) {
    if (!(c.off_force >= 0.0) || !(c.on_force > c.off_force)) {
      throw std::invalid_argument("StateEstimator: contact hysteresis needs on_force > off_force >= 0");
    }
  }
}

void StateEstimator::step(const SensorFrame& in, EstimateFrame& out) noexcept {
  out.num_joints = in.num_joints;
  out.q = in.q;
  out.qd = in.qd;
  // The IMU is mounted on the pelvis with its axes aligned to the pelvis frame (common/robot/README.md).
  out.base_orientation = in.imu_orientation;
  out.base_angular_velocity = rotate(in.imu_orientation, in.imu_angular_velocity);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const double fn = in.contact_force[c].z;
    if (contact_[c] && fn < config_.contacts[c].off_force) contact_[c] = false;
    if (!contact_[c] && fn > config_.contacts[c].on_force) contact_[c] = true;
  }
  out.contact = contact_;
  out.centroidal_valid = false;  // see the header: centroidal estimation lands with issue 5
}

}  // namespace toro::estimation
