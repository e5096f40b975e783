#include "toro/dcm_planner/record.hpp"

namespace toro::planning {

std::vector<std::string> recordColumns() {
  std::vector<std::string> c{"tick", "time", "phase", "valid"};
  for (const char* v :
       {"com", "com_v", "com_a", "dcm", "vrp", "com_ref", "com_v_ref", "com_a_ref", "dcm_cutoff"}) {
    for (const char* a : {"x", "y", "z"}) c.push_back(std::string(v) + "_" + a);
  }
  for (const char* v : {"mask_x",
                        "condition",
                        "alpha",
                        "b",
                        "elbow_min",
                        "arm_singularity",
                        "push_saturated",
                        "cam_ref_y",
                        "cam_rate_ref_y",
                        "cam_region",
                        "r_hand_active",
                        "l_hand_active",
                        "waist_ref_qx",
                        "waist_ref_qy",
                        "waist_ref_qz",
                        "waist_ref_qw",
                        "command_time",
                        "switch_time",
                        "switch_cause",
                        "detach_time",
                        "detach_cause",
                        "standing_time",
                        "z_f"}) {
    c.emplace_back(v);
  }
  return c;
}

void fillRecord(std::uint64_t k, const PlannerInput& in, const PlannerOutput& p, const PhasePlanner& planner,
                std::span<double> row) noexcept {
  std::size_t i = 0;
  row[i++] = static_cast<double>(k);
  row[i++] = in.time;
  row[i++] = static_cast<double>(static_cast<int>(p.phase));
  row[i++] = in.estimate_valid ? 1.0 : 0.0;
  for (const Vec3* v : {&in.com, &in.com_velocity, &in.com_acceleration, &in.dcm, &in.vrp,
                        &p.com_position_ref, &p.com_velocity_ref, &p.com_acceleration_ref, &p.dcm_cutoff}) {
    row[i++] = v->x;
    row[i++] = v->y;
    row[i++] = v->z;
  }
  for (double v : {p.com_impedance_mask[0] ? 1.0 : 0.0,
                   p.condition,
                   p.alpha,
                   in.dcm_time_constant,
                   p.elbow_angle_min,
                   p.arm_singularity ? 1.0 : 0.0,
                   p.push_saturated ? 1.0 : 0.0,
                   p.cam_ref.y,
                   p.cam_rate_ref.y,
                   static_cast<double>(p.cam_region),
                   p.active_contacts[2] ? 1.0 : 0.0,
                   p.active_contacts[3] ? 1.0 : 0.0,
                   p.waist_orientation_ref.x,
                   p.waist_orientation_ref.y,
                   p.waist_orientation_ref.z,
                   p.waist_orientation_ref.w,
                   planner.commandTime(),
                   planner.switchTime(),
                   static_cast<double>(planner.switchCause()),
                   planner.detachTime(),
                   static_cast<double>(planner.detachCause()),
                   planner.standingTime(),
                   planner.riseHeightTarget()}) {
    row[i++] = v;
  }
}

}  // namespace toro::planning
