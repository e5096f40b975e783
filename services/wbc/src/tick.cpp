#include "toro/wbc/tick.hpp"

#include "toro/core/enum_table.hpp"

namespace toro::wbc {

const char* toString(InputCheck check) noexcept {
  return core::enumEntry<InputCheck::kBadJointCount>(check, {"ok", "no valid estimate", "bad joint count"},
                                                     "?");
}

TickDecision runTick(WholeBodyController& controller, InputCheck check, const WbcInput& in,
                     WbcOutput& out) noexcept {
  TickDecision d;
  if (check != InputCheck::kOk) {
    d.message = check == InputCheck::kNoValidEstimate ? "no estimate" : "bad joint count";
    return d;
  }
  const WbcStepStatus st = controller.step(in, out);
  d.qp_run = true;
  d.record_status = static_cast<std::uint8_t>(st);
  switch (st) {
    case WbcStepStatus::kOk:
      d.torque = true;
      break;
    case WbcStepStatus::kFallback:
      d.torque = true;
      d.message = "qp fallback";
      break;
    case WbcStepStatus::kFailed:
      d.message = "failed: damping";
      break;
    case WbcStepStatus::kInvalidInput:
      d.message = "invalid input";
      break;
  }
  return d;
}

}  // namespace toro::wbc
