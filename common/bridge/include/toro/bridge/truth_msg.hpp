#pragma once
// The simulator's ground truth as a toro/ground_truth sample: one definition for the bridge node (a
// simulator back-end's truth) and the drive emulator (the CAN path's plant), so that the estimator is
// checked the same way on both.
#include "toro/bridge/readout.hpp"
#include "toro/node/convert.hpp"

namespace toro::bridge {

/// Fills every field of `out` but the header from `t`. Real-time safe (no allocation).
inline void fillGroundTruth(const GroundTruthReadout& t, msg::GroundTruth& out) noexcept {
  node::set(out.base_position(), t.base_position);
  node::set(out.base_orientation(), t.base_orientation);
  node::set(out.base_linear_velocity(), t.base_linear_velocity);
  node::set(out.base_angular_velocity(), t.base_angular_velocity);
  node::set(out.com_position(), t.com_position);
  node::set(out.com_velocity(), t.com_velocity);
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    node::set(out.contact_wrenches()[c].force(), t.contact_wrench_world[c].force);
    node::set(out.contact_wrenches()[c].torque(), t.contact_wrench_world[c].torque);
    out.contact_flags()[c] = t.in_contact[c];
  }
  node::set(out.external_force(), t.external_force);
}

}  // namespace toro::bridge
