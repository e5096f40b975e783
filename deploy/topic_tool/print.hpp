#pragma once
// Human-readable one-sample dumps for `toro_topic echo` (YAML-like, one sample per block).
#include <ostream>

#include "toro/dds/types.hpp"

namespace toro::topic_tool {

void print(std::ostream& os, const msg::RobotState& s);
void print(std::ostream& os, const msg::GroundTruth& s);
void print(std::ostream& os, const msg::EstimatedState& s);
void print(std::ostream& os, const msg::PlannerCommand& s);
void print(std::ostream& os, const msg::MotionCommand& s);
void print(std::ostream& os, const msg::JointCommand& s);
void print(std::ostream& os, const msg::WbcStatus& s);
void print(std::ostream& os, const msg::OperatorRequest& s);
void print(std::ostream& os, const msg::ProcessHealth& s);

}  // namespace toro::topic_tool
