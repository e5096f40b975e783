#pragma once
// The dcm_planner's one conversion between its messages and toro::planning's types. Real-time safe (no
// allocation once the message's sequences are reserved, no exceptions).
#include "toro/dcm_planner/planner.hpp"
#include "toro/dds/types.hpp"

namespace toro::planning {

msg::StandUpPhase toMsg(Phase p) noexcept;
/// The IDL has no push-timeout cause: a push that ended by push.max_duration never met its condition
/// (SWITCH_NOT_REACHED on the topic; planner.csv and the report keep the timeout apart).
msg::SwitchCause toMsg(SwitchCause c) noexcept;

/// EstimatedState(k) -> the planner's input.
void toInput(const msg::EstimatedState& estimate, PlannerInput& in) noexcept;
/// The planner's output and its phase times -> PlannerCommand (the header is the caller's).
void toMsg(const PlannerOutput& out, const PhasePlanner& planner, msg::PlannerCommand& command) noexcept;

/// What an operator request is to the planner.
enum class RequestKind {
  kOther,           ///< a command for someone else (push, stop, rearm, ...)
  kStartStandUp,    ///< OP_START_STANDUP, well formed
  kUnknownCommand,  ///< a command outside the enum: malformed, refused
  kMalformedStart,  ///< OP_START_STANDUP carrying a body, force or duration: refused
};
RequestKind classify(const msg::OperatorRequest& request) noexcept;

}  // namespace toro::planning
