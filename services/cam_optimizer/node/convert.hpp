#pragma once
// The cam_optimizer's one conversion between its messages and toro::cam's types. Real-time safe (no
// allocation once the message's sequences are reserved, no exceptions).
#include "toro/cam_optimizer/optimizer.hpp"
#include "toro/dds/types.hpp"

namespace toro::cam {

/// PlannerCommand(k) (+ the EstimatedState of the tick, nullptr if none) -> the optimizer's input.
void toInput(const msg::PlannerCommand& plan, const msg::EstimatedState* estimate, MotionInput& in) noexcept;

/// The optimizer's output -> MotionCommand. The phase is the input's; the header is the caller's.
void toMsg(const MotionInput& in, const MotionOutput& out, msg::MotionCommand& command) noexcept;

}  // namespace toro::cam
