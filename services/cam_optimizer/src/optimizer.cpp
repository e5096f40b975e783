#include "toro/cam_optimizer/optimizer.hpp"

namespace toro::cam {

void MotionOptimizer::step(const MotionReference& in, MotionCommand& out) noexcept {
  out.reference = in;
  out.joint_velocity.fill(0.0);
  out.cam_achieved = Vec3{};
  out.optimized = false;
}

}  // namespace toro::cam
