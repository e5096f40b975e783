#pragma once
// The wbc's one conversion between its messages and toro::wbc's types, and wbc.csv's rows (recorded from
// the published status, so the file says what the bus saw). Real-time safe (no allocation once the
// messages' sequences are reserved, no exceptions).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/dds/types.hpp"
#include "toro/wbc/tick.hpp"

namespace toro::wbc {

/// EstimatedState(k) + MotionCommand(k) -> the controller's input. A MotionCommand without the robot's
/// joint command makes the free joints hold their current position (`held_posture` true).
InputCheck toInput(const msg::EstimatedState& estimate, const msg::MotionCommand& motion, WbcInput& in,
                   bool& held_posture) noexcept;

msg::QpStatus toMsg(qp::QpStatus s) noexcept;

/// The decision and the controller's results -> JointCommand and WbcStatus (headers are the caller's).
/// Damping: zero torques, `damping` gains, the status saying why through qp_status.
void toMsg(const TickDecision& d, const WbcOutput& out, const Eigen::VectorXd& damping,
           msg::JointCommand& command, msg::WbcStatus& status) noexcept;

/// wbc.csv: the columns (start-up only) and the row of tick k from the published status.
std::vector<std::string> recordColumns();
void fillRecord(std::uint64_t k, const TickDecision& d, const WbcInput& in, const msg::WbcStatus& status,
                std::span<double> row) noexcept;

}  // namespace toro::wbc
