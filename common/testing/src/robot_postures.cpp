#include "toro/testing/robot_postures.hpp"

#include <toro/posture/scenario.hpp>
#include <toro/posture/solver.hpp>

#include <map>
#include <stdexcept>

namespace toro::testing {

const model::Model& toroModel() {
  static const model::Model kModel = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  return kModel;
}

const Eigen::VectorXd& solvedPosture(const std::string& name) {
  static std::map<std::string, Eigen::VectorXd> solved;  // map: references stay valid as it grows
  const auto it = solved.find(name);
  if (it != solved.end()) return it->second;
  const posture::Scenario s = name == "standing"
                                  ? posture::standingScenario()
                                  : core::loadConfig<posture::Scenario>(
                                        std::string(TORO_POSTURE_SCENARIO_DIR) + "/" + name + ".yaml");
  const posture::PostureSolution sol = posture::PostureSolver(toroModel()).solve(s);
  if (!sol.converged) throw std::runtime_error("posture '" + s.name + "' did not converge");
  return solved.emplace(name, sol.q).first->second;
}

}  // namespace toro::testing
