#pragma once
// What the wbc commands for one tick, beyond the controller's step: no QP on an estimate that is not
// valid (the estimator's centroidal part may not be running yet) or whose sizes are not the robot's, and
// joint damping (zero torques) whenever the controller cannot give torques.
#include <cstdint>

#include "toro/wbc/whole_body_controller.hpp"

namespace toro::wbc {

/// The tick's input as the wbc node found it.
enum class InputCheck : std::uint8_t {
  kOk,               ///< WbcInput filled from a valid estimate of the robot's size
  kNoValidEstimate,  ///< EstimatedState.valid false
  kBadJointCount,    ///< the estimate's joint vectors are not the robot's size
};
const char* toString(InputCheck check) noexcept;

/// The decision of one tick.
struct TickDecision {
  bool torque = false;  ///< true: command WbcOutput::tau; false: joint damping with zero torques
  bool qp_run = false;  ///< the controller stepped (false: its results are stale)
  /// wbc.csv step_status: the WbcStepStatus (0 ok, 1 QP fallback, 2 failed, 3 invalid input) or 4 (no step).
  std::uint8_t record_status = 4;
  const char* message = "";  ///< health message, a short literal
};

/// Steps the controller when `check` allows it and decides what to command. Real-time safe (the
/// controller's step promise; no allocation, no exception).
TickDecision runTick(WholeBodyController& controller, InputCheck check, const WbcInput& in,
                     WbcOutput& out) noexcept;

}  // namespace toro::wbc
