#include "toro/cam_optimizer/record.hpp"

#include <iterator>
#include <sstream>

namespace toro::cam {

std::vector<std::string> recordColumns() {
  std::istringstream names(
      "tick time phase status qp_variables cam_ref_x cam_ref_y cam_ref_z cam_achieved_x cam_achieved_y "
      "cam_achieved_z waist_cmd_qx waist_cmd_qy waist_cmd_qz waist_cmd_qw waist_omega_cmd_x "
      "waist_omega_cmd_y waist_omega_cmd_z r_elbow_cmd l_elbow_cmd r_shoulder_pitch_cmd l_shoulder_pitch_cmd "
      "fallback_consecutive");
  return {std::istream_iterator<std::string>(names), std::istream_iterator<std::string>()};
}

MotionRecord::MotionRecord(const model::Model& model) {
  for (std::size_t i = 0; const char* n : {"r_elbow", "l_elbow", "r_shoulder_pitch", "l_shoulder_pitch"}) {
    arm_joints_[i++] = model.jointId(n);
  }
}

void MotionRecord::fill(std::uint64_t k, const MotionInput& in, const MotionOutput& r,
                        std::span<double> row) const noexcept {
  std::size_t i = 0;
  for (double v : {static_cast<double>(k), in.time, static_cast<double>(in.phase),
                   static_cast<double>(r.status), static_cast<double>(r.qp_variables)}) {
    row[i++] = v;
  }
  for (const Eigen::Vector3d* v : {&r.cam_ref, &r.cam_achieved}) {
    for (int a = 0; a < 3; ++a) row[i++] = (*v)[a];
  }
  for (int a = 0; a < 4; ++a) row[i++] = r.waist_orientation.coeffs()[a];  // x, y, z, w
  for (int a = 0; a < 3; ++a) row[i++] = r.waist_angular_velocity[a];
  for (Eigen::Index j : arm_joints_) row[i++] = r.joint_position[j];
  row[i] = static_cast<double>(r.fallback_consecutive);
}

}  // namespace toro::cam
