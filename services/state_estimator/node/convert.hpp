#pragma once
// The state_estimator's one conversion between its messages and toro::estimation's types. Real-time safe
// (no allocation once the message's sequences are reserved, no exceptions).
#include "toro/dds/types.hpp"
#include "toro/state_estimator/estimator.hpp"
#include "toro/state_estimator/wbc_feedback.hpp"

namespace toro::estimation {

/// RobotState -> the estimator's sensor frame (missing velocities NaN, missing torques 0: the estimator
/// rejects what it cannot use).
void toFrame(const msg::RobotState& state, SensorFrame& frame) noexcept;
void toTruth(const msg::GroundTruth& truth, TruthFrame& frame) noexcept;
WbcReport toWbcReport(const msg::WbcStatus& status) noexcept;
/// The estimate -> EstimatedState (the header is the caller's).
void toMsg(const EstimateFrame& estimate, msg::EstimatedState& out) noexcept;

}  // namespace toro::estimation
