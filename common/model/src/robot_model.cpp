#include "toro/model/robot_model.hpp"

#include <stdexcept>

#include "toro/core/robot_layout.hpp"

namespace toro::model {

Model loadRobotModel(const std::string& urdf_path) {
  Model m;
  try {
    m = loadModelFromUrdfFile(urdf_path);
  } catch (const ModelError& e) {
    throw std::invalid_argument(std::string("robot model: ") + e.what());
  }
  if (m.njoints != static_cast<int>(kNumJoints)) {
    throw std::invalid_argument("robot model " + urdf_path + ": " + std::to_string(m.njoints) +
                                " joints, the message layout has " + std::to_string(kNumJoints));
  }
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    if (m.joint_names[j] != kJointNames[j]) {
      throw std::invalid_argument("robot model " + urdf_path + ": joint " + std::to_string(j) + " is '" +
                                  m.joint_names[j] + "', the message layout expects '" +
                                  std::string(kJointNames[j]) + "'");
    }
  }
  return m;
}

}  // namespace toro::model
