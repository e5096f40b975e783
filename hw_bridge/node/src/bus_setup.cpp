#include "toro/hw_bridge/bus_setup.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "toro_canopen/bus_planner.hpp"

namespace toro::hw_bridge {

std::string defaultBusFile() {
  return TORO_HW_DEFAULT_BUS_FILE;
}

canopen::BusPlan loadPlanForRun(const std::string& path, const std::string& run_dir) {
  canopen::BusPlan plan = canopen::loadBusPlan(path.empty() ? defaultBusFile() : path);
  std::vector<std::string> joints(kJointNames.begin(), kJointNames.end());
  canopen::checkJointCoverage(plan, joints);
  if (plan.transport == can::BusConfig::Kind::kUserSpace && plan.runDir.empty() && !run_dir.empty()) {
    // One run's hubs must not meet another run's endpoints (tests run next to demos).
    plan.runDir = run_dir + "/can";
    std::filesystem::create_directories(plan.runDir);
  }
  return plan;
}

JointMap makeJointMap(const std::vector<std::string>& plan_joint_names) {
  JointMap m;
  m.plan_of_robot.fill(-1);
  m.robot_of_plan.assign(plan_joint_names.size(), -1);
  for (std::size_t p = 0; p < plan_joint_names.size(); ++p) {
    for (std::size_t r = 0; r < kNumJoints; ++r) {
      if (kJointNames[r] == plan_joint_names[p]) {
        m.plan_of_robot[r] = static_cast<int>(p);
        m.robot_of_plan[p] = static_cast<int>(r);
      }
    }
    if (m.robot_of_plan[p] < 0) {
      throw canopen::BusConfigError("bus plan joint '" + plan_joint_names[p] +
                                    "' is not a joint of the robot");
    }
  }
  for (std::size_t r = 0; r < kNumJoints; ++r) {
    if (m.plan_of_robot[r] < 0) {
      throw canopen::BusConfigError("bus plan drives no joint '" + std::string(kJointNames[r]) + "'");
    }
  }
  return m;
}

int contactOfSensor(const std::string& name) {
  static const std::array<std::pair<const char*, const char*>, 4> kMap = {
      {{"r_foot_ft", "r_sole"}, {"l_foot_ft", "l_sole"}, {"r_hand_ft", "r_hand"}, {"l_hand_ft", "l_hand"}}};
  for (const auto& [sensor, contact] : kMap) {
    if (name != sensor) continue;
    for (std::size_t c = 0; c < kNumContacts; ++c) {
      if (kContactNames[c] == contact) return static_cast<int>(c);
    }
  }
  return -1;
}

std::string describePlan(const canopen::BusPlan& plan) {
  std::ostringstream os;
  const auto loads = canopen::computeBusLoad(plan);
  os << "bus plan " << plan.sourceFile << " (" << can::toString(plan.transport) << ", " << plan.rateHz
     << " Hz, limit " << plan.loadLimit * 100 << " %):";
  for (std::size_t b = 0; b < plan.buses.size(); ++b) {
    const auto& bus = plan.buses[b];
    char load[96];
    std::snprintf(load, sizeof load, " %zu frames/cycle, %.1f us/cycle, load %.1f %%",
                  loads[b].framesPerCycle, loads[b].busTimePerCycleUs, loads[b].load * 100);
    os << "\n  " << bus.name << " [" << bus.interface << "] " << bus.drives.size() << " drives, "
       << bus.sensors.size() << " sensors," << load;
  }
  return os.str();
}

}  // namespace toro::hw_bridge
