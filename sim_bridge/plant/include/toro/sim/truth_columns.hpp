#pragma once
// The ground-truth columns of a recording (sim_bridge's bridge.csv, the drive emulator's
// ground_truth.csv): one definition, so that toro_report and the tests read both the same way.
#include <cstddef>
#include <string>
#include <vector>

#include "toro/sim/plant.hpp"

namespace toro::sim {

/// Number of ground-truth columns (kGroundTruthColumnCount values per row).
inline constexpr std::size_t kGroundTruthColumnCount = 22 + 3 * kNumContacts;

/// Appends the column names: gt_base_{x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz}, gt_com_{x,y,z,vx,vy,vz},
/// gt_ext_{fx,fy,fz}, then gt_<contact>_{fx,fy,fz} (world axes, environment on robot). Start-up.
void appendGroundTruthColumns(std::vector<std::string>& names);

/// Writes the kGroundTruthColumnCount values of `t` in column order to `out`. Real-time safe.
void writeGroundTruthRow(const GroundTruthReadout& t, double* out) noexcept;

}  // namespace toro::sim
