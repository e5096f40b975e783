#pragma once
// Which of the wbc's reports feeds the CoM observer eq. (23)-(24) of tick k, and when it counts.
#include <array>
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

/// The wbc's reports of the last few ticks, so that the observer of tick k takes the force of the command
/// that drove the plant's step into RobotState(k), not merely the newest report. With a command delay d
/// (ticks from a state to the step its command drives: lockstep's lockstep_command_delay, 1 in realtime
/// and on the robot, whose bridges apply a cycle's answer from the next cycle) that step applied the
/// command of tick k-1-d, or, when that one came late, the newest older one the bridge still held.
class WbcReportHistory {
 public:
  /// Reports kept (by tick): room for d + 1 + kMaxHeld ticks of reports.
  static constexpr std::size_t kCapacity = 8;
  /// How much older than k-1-d the applied command may be: the bridges hold a command that long before
  /// their watchdog (realtime_max_lag, 3 in production) stops them.
  static constexpr std::uint64_t kMaxHeld = 3;

  /// Keeps the report of `tick` (a repeated tick replaces the earlier one). Real-time safe.
  void add(std::uint64_t tick, const WbcReport& report) noexcept;
  /// The report of the command that drove the step into RobotState(k) with command delay `delay`: the
  /// newest kept report of a tick in [k-1-delay-kMaxHeld, k-1-delay] (the first command drives every step
  /// before it: target tick 0 while k-1-delay < 0); nullptr at k = 0 (no step yet) or when none is kept.
  /// Real-time safe (bounded: kMaxHeld + 1 look-ups).
  const WbcReport* appliedBefore(std::uint64_t k, std::uint64_t delay) const noexcept;

 private:
  struct Entry {
    bool valid = false;
    std::uint64_t tick = 0;
    WbcReport report;
  };
  std::array<Entry, kCapacity> entries_{};
};

}  // namespace toro::estimation
