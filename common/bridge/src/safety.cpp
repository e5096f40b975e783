#include "toro/bridge/safety.hpp"

#include <algorithm>
#include <cmath>

#include "toro/core/enum_table.hpp"

namespace toro::bridge {

const char* toString(CommandVerdict v) noexcept {
  return core::enumEntry<CommandVerdict::kFutureTick>(
      v,
      {"ok", "wrong number of joints", "non-finite torque", "non-finite damping", "damping out of range",
       "stale tick", "tick from the future"},
      "unknown");
}

CommandVerdict checkCommand(std::span<const double> torque, std::span<const double> damping,
                            std::uint64_t command_tick, std::uint64_t bridge_tick,
                            const CommandLimits& limits) noexcept {
  if (torque.size() != limits.num_joints) return CommandVerdict::kWrongSize;
  if (!damping.empty() && damping.size() != limits.num_joints) return CommandVerdict::kWrongSize;
  for (double t : torque) {
    if (!std::isfinite(t)) return CommandVerdict::kNonFiniteTorque;
  }
  for (double d : damping) {
    if (!std::isfinite(d)) return CommandVerdict::kNonFiniteDamping;
    if (d < 0.0 || d > limits.max_damping) return CommandVerdict::kDampingOutOfRange;
  }
  if (command_tick > bridge_tick) return CommandVerdict::kFutureTick;
  if (bridge_tick - command_tick > limits.max_tick_lag) return CommandVerdict::kStaleTick;
  return CommandVerdict::kOk;
}

void safeDampingTorque(std::span<const double> joint_velocity, std::span<const double> damping,
                       std::span<const double> effort_limit, std::span<double> torque_out) noexcept {
  const std::size_t n = torque_out.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double qd = std::isfinite(joint_velocity[i]) ? joint_velocity[i] : 0.0;
    torque_out[i] = std::clamp(-damping[i] * qd, -effort_limit[i], effort_limit[i]);
  }
}

std::size_t clampTorque(std::span<const double> torque, std::span<const double> effort_limit,
                        std::span<double> torque_out) noexcept {
  std::size_t clamped = 0;
  for (std::size_t i = 0; i < torque_out.size(); ++i) {
    torque_out[i] = std::clamp(torque[i], -effort_limit[i], effort_limit[i]);
    if (torque_out[i] != torque[i]) ++clamped;
  }
  return clamped;
}

}  // namespace toro::bridge
