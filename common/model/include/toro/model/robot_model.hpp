#pragma once
// The one way a process loads the robot: the URDF's model, checked against the message layout of
// toro/core/robot_layout.hpp (every per-joint vector on the bus is in kJointNames order).
#include <string>

#include "toro/model/model.hpp"

namespace toro::model {

/// Loads `urdf_path` (floating base) and checks that its movable joints are kJointNames, in that order.
/// Throws std::invalid_argument "robot model <path>: <problem>" (bad input: the processes exit with code 2).
/// Start-up only.
Model loadRobotModel(const std::string& urdf_path);

}  // namespace toro::model
