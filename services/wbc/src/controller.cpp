#include "toro/wbc/controller.hpp"

#include <cmath>
#include <stdexcept>

namespace toro::wbc {

DampingPlaceholderController::DampingPlaceholderController(double damping) : damping_(damping) {
  if (!(damping > 0.0) || !std::isfinite(damping)) {
    throw std::invalid_argument("wbc damping must be a finite positive number [N m s/rad]");
  }
}

void DampingPlaceholderController::step(const WbcInput& in, WbcOutput& out) noexcept {
  out.num_joints = in.num_joints;
  for (std::size_t i = 0; i < in.num_joints; ++i) out.torque[i] = -damping_ * in.qd[i];
  out.qp_run = false;
}

}  // namespace toro::wbc
