#pragma once
// When the wbc's report of tick k-1 feeds the CoM observer eq. (23)-(24) of tick k.
#include <cstdint>

#include "toro/core/types.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation {

/// What the estimator reads of a WbcStatus.
struct WbcReport {
  bool qp_solved = false;            ///< the QP solved (optimal, or stopped at its iteration limit)
  std::uint32_t fallback_ticks = 0;  ///< > 0: the wbc applied its last good solution
  Vec3 com_force_achieved;           ///< [N] world, the applied solution's CoM force
};

/// The achieved force is the applied solution's when the QP solved, or when the wbc fell back on its last
/// good solution; a damping fallback reports zero, which is no support and must not be read as free fall.
/// Real-time safe.
CoMForceFeedback feedbackFrom(const WbcReport& report) noexcept;

}  // namespace toro::estimation
