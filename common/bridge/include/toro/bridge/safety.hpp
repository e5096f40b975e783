#pragma once
// Command checking and safe-mode logic shared by sim_bridge and hw_bridge. No DDS, no hardware: the
// bridges feed it what they received and apply what it decides.
#include <cstddef>
#include <cstdint>
#include <span>

namespace toro::bridge {

/// Why a bridge is in safe mode; the same bits as SAFE_* in idl/Operations.idl.
enum SafeReason : std::uint32_t {
  kSafeCommandTimeout = 1,    // application watchdog on JointCommand header ticks
  kSafeDeadlineMissed = 2,    // DDS deadline on JointCommand
  kSafeMalformedCommand = 4,  // NaN/Inf, wrong size, out-of-range damping, stale or future tick
  kSafeOperator = 8,          // operator request
  kSafeDriveFault = 16,       // hardware: drive fault, heartbeat loss, bus-off, PDO timeout
  kSafeStartup = 32,          // no command within the start-up timeout
};

enum class CommandVerdict { kOk, kWrongSize, kNonFiniteTorque, kNonFiniteDamping, kDampingOutOfRange, kStaleTick, kFutureTick };
const char* toString(CommandVerdict v) noexcept;

struct CommandLimits {
  std::size_t num_joints = 0;
  double max_damping = 200.0;      // [N·m·s/rad] largest safety damping gain accepted from a sender
  std::uint64_t max_tick_lag = 0;  // a command for tick j is accepted at bridge tick k if k - lag <= j <= k
};

/// Checks a JointCommand before anything of it is used. `damping` may be empty (the bridge's own safe
/// damping is then used). Real-time safe: O(n), no allocation, no exceptions.
CommandVerdict checkCommand(std::span<const double> torque, std::span<const double> damping,
                            std::uint64_t command_tick, std::uint64_t bridge_tick, const CommandLimits& limits) noexcept;

/// Sticky safe-mode latch: any trip() enters safe mode; only rearm() leaves it.
class SafetySupervisor {
 public:
  /// Enters (or stays in) safe mode, adding `reason`. Real-time safe.
  void trip(std::uint32_t reason) noexcept { reasons_ |= reason; }
  /// Leaves safe mode on an explicit operator re-arm. Returns whether it was in safe mode.
  bool rearm() noexcept {
    const bool was = reasons_ != 0;
    reasons_ = 0;
    ++rearm_count_;
    return was;
  }
  bool safe() const noexcept { return reasons_ != 0; }
  std::uint32_t reasons() const noexcept { return reasons_; }
  std::uint32_t rearmCount() const noexcept { return rearm_count_; }

 private:
  std::uint32_t reasons_ = 0;
  std::uint32_t rearm_count_ = 0;
};

/// Safe-mode torques: tau_i = clamp(-d_i * qdot_i, +-limit_i). All spans have the joint count. Real-time safe.
void safeDampingTorque(std::span<const double> joint_velocity, std::span<const double> damping,
                       std::span<const double> effort_limit, std::span<double> torque_out) noexcept;

/// Clamps commanded torques to +-limit. Returns how many were clamped. Real-time safe.
std::size_t clampTorque(std::span<const double> torque, std::span<const double> effort_limit,
                        std::span<double> torque_out) noexcept;

}  // namespace toro::bridge
