#pragma once
// What hw_bridge and drive_emulator must agree on: which bus file, where the user-space bus sockets
// live, and how the plan's devices map onto the robot's joint and contact order. Start-up only
// (allocates, throws).
#include <array>
#include <string>
#include <vector>

#include "toro/core/robot_layout.hpp"
#include "toro_canopen/bus_config.hpp"

namespace toro::hw_bridge {

/// The shipped bus plan (hw_bridge/canopen/config/toro_buses.yaml).
std::string defaultBusFile();

/// Loads the bus file (`path`, empty = defaultBusFile()), checks that it drives exactly the robot's
/// joints (kJointNames) and resolves where the user-space hubs live: the plan's run_dir when set,
/// else `<run_dir>/can` of the run (created), else the abstract namespace. Throws
/// canopen::BusConfigError naming the file and the problem.
canopen::BusPlan loadPlanForRun(const std::string& path, const std::string& run_dir);

/// Index maps between the plan order (bus by bus, drive by drive) and the robot order (kJointNames).
struct JointMap {
  std::array<int, kNumJoints> plan_of_robot{};  ///< plan index of robot joint r
  std::vector<int> robot_of_plan;               ///< robot index of plan joint p
};
JointMap makeJointMap(const std::vector<std::string>& plan_joint_names);

/// Contact (kContactNames index) an F/T sensor measures, from its name: <side>_foot_ft -> <side>_sole,
/// <side>_hand_ft -> <side>_hand. -1 when the name does not follow that convention.
int contactOfSensor(const std::string& sensor_name);

/// Human-readable bus plan: buses, devices, frames and load at the plan rate (for logs and reports).
std::string describePlan(const canopen::BusPlan& plan);

}  // namespace toro::hw_bridge
