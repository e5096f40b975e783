#pragma once
// The real robot and its solved postures, for the tests and benchmarks of the controllers: loaded and
// solved once per executable.
#include <toro/model/model.hpp>

#include <Eigen/Core>
#include <string>

namespace toro::testing {

/// The project's URDF (common/robot/toro.urdf).
const model::Model& toroModel();

/// The configuration toro_posture solves for scenario `name`: "standing" is posture::standingScenario()
/// (soles flat on z = 0, slightly bent knees), any other name common/posture/scenarios/<name>.yaml.
/// Throws std::runtime_error when the solver does not converge.
const Eigen::VectorXd& solvedPosture(const std::string& name);

}  // namespace toro::testing
