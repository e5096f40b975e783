#pragma once
// Binds every generated toro message to its PubSubType and names the topics of DESIGN.md §2.
#include <CommonPubSubTypes.h>
#include <ControlPubSubTypes.h>
#include <EstimationPubSubTypes.h>
#include <OperationsPubSubTypes.h>
#include <PlanningPubSubTypes.h>
#include <RobotStatePubSubTypes.h>

#include "toro/dds/participant.hpp"

namespace toro::dds {

#define TORO_DDS_TYPE(T)                  \
  template <>                             \
  struct TypeSupportOf<toro::msg::T> {    \
    using type = toro::msg::T##PubSubType; \
  }
TORO_DDS_TYPE(RobotState);
TORO_DDS_TYPE(GroundTruth);
TORO_DDS_TYPE(EstimatedState);
TORO_DDS_TYPE(PlannerCommand);
TORO_DDS_TYPE(MotionCommand);
TORO_DDS_TYPE(JointCommand);
TORO_DDS_TYPE(WbcStatus);
TORO_DDS_TYPE(OperatorRequest);
TORO_DDS_TYPE(ProcessHealth);
#undef TORO_DDS_TYPE

namespace topics {
inline constexpr const char* kRobotState = "toro/robot_state";
inline constexpr const char* kGroundTruth = "toro/ground_truth";
inline constexpr const char* kEstimatedState = "toro/estimated_state";
inline constexpr const char* kPlannerCommand = "toro/planner_command";
inline constexpr const char* kMotionCommand = "toro/motion_command";
inline constexpr const char* kJointCommand = "toro/joint_command";
inline constexpr const char* kWbcStatus = "toro/wbc_status";
inline constexpr const char* kOperatorRequest = "toro/operator_request";
inline constexpr const char* kProcessHealth = "toro/process_health";
}  // namespace topics

}  // namespace toro::dds
