#include "wbc_test_support.hpp"

#include <toro/posture/scenario.hpp>
#include <toro/posture/solver.hpp>

#include <stdexcept>

namespace toro::wbc::test {

const model::Model& toroModel() {
  static const model::Model m = model::loadModelFromUrdfFile(TORO_URDF_PATH);
  return m;
}

namespace {
Eigen::VectorXd solvePosture(const posture::Scenario& s) {
  const posture::PostureSolver solver(toroModel());
  const posture::PostureSolution sol = solver.solve(s);
  if (!sol.converged) throw std::runtime_error("posture '" + s.name + "' did not converge");
  return sol.q;
}
}  // namespace

const Eigen::VectorXd& standingConfiguration() {
  static const Eigen::VectorXd q = solvePosture(posture::standingScenario());
  return q;
}

const Eigen::VectorXd& wallConfiguration() {
  static const Eigen::VectorXd q =
      solvePosture(posture::loadScenarioFile(std::string(TORO_POSTURE_SCENARIO_DIR) + "/wall.yaml"));
  return q;
}

const Eigen::VectorXd& chairConfiguration() {
  static const Eigen::VectorXd q =
      solvePosture(posture::loadScenarioFile(std::string(TORO_POSTURE_SCENARIO_DIR) + "/chair.yaml"));
  return q;
}

WbcConfig scenarioConfig(const std::string& name) {
  return loadWbcConfigFile(std::string(TORO_WBC_CONFIG_DIR) + "/" + name + ".yaml");
}

WbcInput restInput(const model::Model& model, const Eigen::VectorXd& q, bool hands_active) {
  WbcInput in(model);
  in.q = q;
  in.v.setZero();
  model::Data data(model);
  model::forwardKinematics(model, data, q);
  in.com_position_cmd = model::centerOfMass(model, data);
  in.com_velocity_cmd.setZero();
  in.com_acceleration_cmd.setZero();
  in.waist_orientation_cmd = Eigen::Quaterniond(q[6], q[3], q[4], q[5]);
  in.waist_angular_velocity_cmd.setZero();
  in.joint_position_cmd = q.tail(model.njoints);
  in.joint_velocity_cmd.setZero();
  in.active_contacts = {true, true, hands_active, hands_active};
  return in;
}

}  // namespace toro::wbc::test
