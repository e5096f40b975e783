#pragma once
// CiA 402 drive profile: the power state machine (controlword / statusword), shared by the master's
// expectation logic and the device-side drive model so both sides obey one transition table.
// Pure functions, no allocation, no exceptions (real-time safe).

#include <cstdint>

namespace toro::canopen {

/// CiA 402 power states (IEC 61800-7-201 §6.2).
enum class PowerState : uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  ///< statusword matches no state pattern
};
const char* toString(PowerState s) noexcept;

/// Controlword commands (bits 7, 3, 2, 1, 0).
enum class Cia402Command : uint8_t {
  kNone,              ///< no recognised command pattern
  kShutdown,          ///< 0xxx x110
  kSwitchOn,          ///< 0xxx 0111
  kSwitchOnEnable,    ///< 0xxx 1111 (switch on + enable operation)
  kDisableVoltage,    ///< 0xxx xx0x
  kQuickStop,         ///< 0xxx x01x
  kDisableOperation,  ///< 0xxx 0111 (same bits as SwitchOn; meaning depends on the state)
  kEnableOperation,   ///< 0xxx 1111
  kFaultReset,        ///< bit 7 rising edge
};

namespace cw {
constexpr uint16_t kSwitchOn = 1u << 0;
constexpr uint16_t kEnableVoltage = 1u << 1;
constexpr uint16_t kQuickStop = 1u << 2;  ///< active low: 0 = quick stop
constexpr uint16_t kEnableOperation = 1u << 3;
constexpr uint16_t kFaultReset = 1u << 7;
constexpr uint16_t kHalt = 1u << 8;
constexpr uint16_t kShutdown = 0x0006;
constexpr uint16_t kSwitchOnCmd = 0x0007;
constexpr uint16_t kDisableVoltage = 0x0000;
constexpr uint16_t kQuickStopCmd = 0x0002;
constexpr uint16_t kDisableOperation = 0x0007;
constexpr uint16_t kEnableOperationCmd = 0x000F;
constexpr uint16_t kFaultResetCmd = 0x0080;
}  // namespace cw

namespace sw {
constexpr uint16_t kReadyToSwitchOn = 1u << 0;
constexpr uint16_t kSwitchedOn = 1u << 1;
constexpr uint16_t kOperationEnabled = 1u << 2;
constexpr uint16_t kFault = 1u << 3;
constexpr uint16_t kVoltageEnabled = 1u << 4;
constexpr uint16_t kQuickStop = 1u << 5;  ///< active low: 0 = quick stop active
constexpr uint16_t kSwitchOnDisabled = 1u << 6;
constexpr uint16_t kWarning = 1u << 7;
constexpr uint16_t kRemote = 1u << 9;
constexpr uint16_t kTargetReached = 1u << 10;
constexpr uint16_t kInternalLimit = 1u << 11;
}  // namespace sw

/// State from a statusword, using the CiA 402 masks (0x4F / 0x6F patterns).
PowerState decodeStatusword(uint16_t statusword) noexcept;
/// Canonical statusword bits 0-6 for a state (voltage-enabled bit set where the power stage is on).
uint16_t encodeStatusword(PowerState s) noexcept;
/// Command pattern of a controlword (FaultReset needs the previous controlword for the edge).
Cia402Command decodeControlword(uint16_t controlword, uint16_t previous_controlword) noexcept;

/// The device's reaction to a controlword: the next state from `current` (transitions 2-12, 15, 16 of
/// the CiA 402 state machine; fault entry 13/14 happens through faults, not commands). Returns
/// `current` when the command does not apply in that state. `quickStopToOperationAllowed` models
/// quick-stop option codes 5-8 (transition 16).
PowerState nextPowerState(PowerState current, uint16_t controlword, uint16_t previous_controlword,
                          bool quick_stop_to_operation_allowed = false) noexcept;

/// The master's side: which controlword moves a drive one step from `current` toward
/// OperationEnabled. In Fault it alternates 0x0000 / 0x0080 to make the rising edge
/// (`previousControlword` is what was sent last cycle). FaultReactionActive gets DisableVoltage.
uint16_t controlwordTowardEnabled(PowerState current, uint16_t previous_controlword) noexcept;

}  // namespace toro::canopen
