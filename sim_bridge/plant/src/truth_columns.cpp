#include "toro/sim/truth_columns.hpp"

namespace toro::sim {

void appendGroundTruthColumns(std::vector<std::string>& names) {
  for (const char* g : {"gt_base_x",  "gt_base_y",  "gt_base_z",  "gt_base_qx", "gt_base_qy", "gt_base_qz",
                        "gt_base_qw", "gt_base_vx", "gt_base_vy", "gt_base_vz", "gt_base_wx", "gt_base_wy",
                        "gt_base_wz", "gt_com_x",   "gt_com_y",   "gt_com_z",   "gt_com_vx",  "gt_com_vy",
                        "gt_com_vz",  "gt_ext_fx",  "gt_ext_fy",  "gt_ext_fz"}) {
    names.emplace_back(g);
  }
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    for (const char* a : {"fx", "fy", "fz"}) names.push_back("gt_" + std::string(kContactNames[c]) + "_" + a);
  }
}

void writeGroundTruthRow(const GroundTruthReadout& t, double* out) noexcept {
  std::size_t i = 0;
  for (double x : {t.base_position.x,         t.base_position.y,         t.base_position.z,
                   t.base_orientation.x,      t.base_orientation.y,      t.base_orientation.z,
                   t.base_orientation.w,      t.base_linear_velocity.x,  t.base_linear_velocity.y,
                   t.base_linear_velocity.z,  t.base_angular_velocity.x, t.base_angular_velocity.y,
                   t.base_angular_velocity.z, t.com_position.x,          t.com_position.y,
                   t.com_position.z,          t.com_velocity.x,          t.com_velocity.y,
                   t.com_velocity.z,          t.external_force.x,        t.external_force.y,
                   t.external_force.z}) {
    out[i++] = x;
  }
  for (std::size_t c = 0; c < kNumContacts; ++c) {
    const auto& f = t.contact_wrench_world[c].force;
    out[i++] = f.x;
    out[i++] = f.y;
    out[i++] = f.z;
  }
}

}  // namespace toro::sim
