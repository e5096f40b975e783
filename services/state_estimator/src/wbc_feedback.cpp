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

void WbcReportHistory::add(std::uint64_t tick, const WbcReport& report) noexcept {
  entries_[tick % kCapacity] = Entry{true, tick, report};
}

const WbcReport* WbcReportHistory::appliedBefore(std::uint64_t k, std::uint64_t delay) const noexcept {
  if (k == 0) return nullptr;
  const std::uint64_t target = k - 1 >= delay ? k - 1 - delay : 0;
  for (std::uint64_t age = 0; age <= kMaxHeld && age <= target; ++age) {
    const Entry& e = entries_[(target - age) % kCapacity];
    if (e.valid && e.tick == target - age) return &e.report;
  }
  return nullptr;
}

}  // namespace toro::estimation
