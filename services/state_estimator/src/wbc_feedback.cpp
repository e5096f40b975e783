#include "toro/state_estimator/wbc_feedback.hpp"

namespace toro::estimation {

CoMForceFeedback feedbackFrom(const WbcReport& r) noexcept {
  CoMForceFeedback f;
  const Vec3& a = r.com_force_achieved;
  if ((r.qp_solved || r.fallback_ticks > 0) && (a.x != 0.0 || a.y != 0.0 || a.z != 0.0)) {
    f.available = true;
    f.force = a;
  }
  return f;
}

}  // namespace toro::estimation
