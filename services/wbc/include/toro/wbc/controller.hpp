#pragma once
// wbc: passivity-based whole-body control (paper §II-B (4)-(7), (22)). No DDS.
//
// Computed now: PLACEHOLDER joint damping, tau = -D qdot, so that the chain runs and commands are safe.
// NOT computed yet (issue 5): the CoM impedance wrench (5), the wrench-distribution QP (6) with friction,
// CoP and torque constraints (22), the joint torques (7). WbcOutput::qp_run stays false.
#include <array>
#include <cstddef>

#include "toro/core/robot_layout.hpp"

namespace toro::wbc {

struct WbcInput {
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> q{}, qd{};
};

struct WbcOutput {
  std::size_t num_joints = 0;
  std::array<double, kNumJoints> torque{};
  bool qp_run = false;
};

class DampingPlaceholderController {
 public:
  explicit DampingPlaceholderController(double damping);  // [N m s/rad], > 0
  /// One control step. Real-time safe: fixed-size data, no allocation, no exceptions.
  void step(const WbcInput& in, WbcOutput& out) noexcept;
  double damping() const noexcept { return damping_; }

 private:
  double damping_;
};

}  // namespace toro::wbc
