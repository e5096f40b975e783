#include "wbc_test_support.hpp"

namespace toro::wbc::test {

WbcConfig scenarioConfig(const std::string& name) {
  return core::loadConfig<WbcConfig>(std::string(TORO_WBC_CONFIG_DIR) + "/" + name + ".yaml");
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
