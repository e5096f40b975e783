// Shared fixtures of the wbc tests and benchmark: the real robot, postures from toro_posture, configs.
#pragma once

#include <toro/model/model.hpp>

#include <Eigen/Core>

#include <string>

#include "toro/testing/robot_postures.hpp"
#include "toro/wbc/config.hpp"
#include "toro/wbc/whole_body_controller.hpp"

namespace toro::wbc::test {

/// The project's URDF (loaded once).
using toro::testing::toroModel;
/// Nominal standing posture (toro_posture standingScenario(): soles flat on z = 0, slightly bent knees).
inline const Eigen::VectorXd& standingConfiguration() {
  return toro::testing::solvedPosture("standing");
}
/// Wall-leaning posture of common/posture/scenarios/wall.yaml (hands on the wall at x = 0.9).
inline const Eigen::VectorXd& wallConfiguration() {
  return toro::testing::solvedPosture("wall");
}
/// Chair posture of common/posture/scenarios/chair.yaml (hands on the armrests).
inline const Eigen::VectorXd& chairConfiguration() {
  return toro::testing::solvedPosture("chair");
}
/// services/wbc/config/<name>.yaml
WbcConfig scenarioConfig(const std::string& name);

/// An input that holds the robot at rest at q: v = 0, CoM and waist commands equal to the current
/// values, joint commands = current joints, zero feedforward, the given contacts active.
WbcInput restInput(const model::Model& model, const Eigen::VectorXd& q, bool hands_active);

}  // namespace toro::wbc::test
