#include "toro_canopen/cia402.hpp"

#include "toro/core/enum_table.hpp"

namespace toro::canopen {

const char* toString(PowerState s) noexcept {
  return core::enumEntry<PowerState::kUnknown>(
      s,
      {"not ready to switch on", "switch on disabled", "ready to switch on", "switched on",
       "operation enabled", "quick stop active", "fault reaction active", "fault", "unknown"},
      "unknown");
}

namespace {
// The CiA 402 statusword table (bits 0-3, 5, 6), read and written from the same rows: a statusword is in
// the first state whose pattern it matches under the mask (the 0x4F rows first); a state is written as
// its pattern plus voltage-enabled (bit 4) where the power stage is on.
struct StatuswordRow {
  PowerState state;
  uint16_t mask;
  uint16_t pattern;
  bool voltage_enabled;
};
constexpr StatuswordRow kStatuswordTable[] = {
    {PowerState::kNotReadyToSwitchOn, 0x004F, 0x0000, false},
    {PowerState::kSwitchOnDisabled, 0x004F, 0x0040, false},
    {PowerState::kFaultReactionActive, 0x004F, 0x000F, true},
    {PowerState::kFault, 0x004F, 0x0008, false},
    {PowerState::kReadyToSwitchOn, 0x006F, 0x0021, false},
    {PowerState::kSwitchedOn, 0x006F, 0x0023, true},
    {PowerState::kOperationEnabled, 0x006F, 0x0027, true},
    {PowerState::kQuickStopActive, 0x006F, 0x0007, true},
};
}  // namespace

PowerState decodeStatusword(uint16_t s) noexcept {
  for (const StatuswordRow& row : kStatuswordTable) {
    if ((s & row.mask) == row.pattern) return row.state;
  }
  return PowerState::kUnknown;
}

uint16_t encodeStatusword(PowerState s) noexcept {
  for (const StatuswordRow& row : kStatuswordTable) {
    if (row.state == s) return row.voltage_enabled ? row.pattern | sw::kVoltageEnabled : row.pattern;
  }
  return 0x0000;  // kUnknown
}

Cia402Command decodeControlword(uint16_t c, uint16_t prev) noexcept {
  if ((c & cw::kFaultReset) && !(prev & cw::kFaultReset)) return Cia402Command::kFaultReset;
  if (c & cw::kFaultReset) return Cia402Command::kNone;                // held high: no new command
  if ((c & 0x0002) == 0) return Cia402Command::kDisableVoltage;        // 0xxx xx0x
  if ((c & 0x0006) == 0x0002) return Cia402Command::kQuickStop;        // 0xxx x01x
  if ((c & 0x0007) == 0x0006) return Cia402Command::kShutdown;         // 0xxx x110
  if ((c & 0x000F) == 0x0007) return Cia402Command::kSwitchOn;         // 0xxx 0111 (= disable operation)
  if ((c & 0x000F) == 0x000F) return Cia402Command::kEnableOperation;  // 0xxx 1111
  return Cia402Command::kNone;
}

PowerState nextPowerState(PowerState cur, uint16_t c, uint16_t prev, bool qs_to_operation) noexcept {
  const Cia402Command cmd = decodeControlword(c, prev);
  switch (cur) {
    case PowerState::kNotReadyToSwitchOn:
      return cur;  // leaves by itself (transition 1)
    case PowerState::kSwitchOnDisabled:
      if (cmd == Cia402Command::kShutdown) return PowerState::kReadyToSwitchOn;  // 2
      return cur;
    case PowerState::kReadyToSwitchOn:
      if (cmd == Cia402Command::kSwitchOn) return PowerState::kSwitchedOn;               // 3
      if (cmd == Cia402Command::kEnableOperation) return PowerState::kOperationEnabled;  // 3 + 4
      if (cmd == Cia402Command::kDisableVoltage || cmd == Cia402Command::kQuickStop)
        return PowerState::kSwitchOnDisabled;  // 7
      return cur;
    case PowerState::kSwitchedOn:
      if (cmd == Cia402Command::kEnableOperation) return PowerState::kOperationEnabled;  // 4
      if (cmd == Cia402Command::kShutdown) return PowerState::kReadyToSwitchOn;          // 6
      if (cmd == Cia402Command::kDisableVoltage || cmd == Cia402Command::kQuickStop)
        return PowerState::kSwitchOnDisabled;  // 10
      return cur;
    case PowerState::kOperationEnabled:
      if (cmd == Cia402Command::kSwitchOn) return PowerState::kSwitchedOn;       // 5 (disable operation)
      if (cmd == Cia402Command::kShutdown) return PowerState::kReadyToSwitchOn;  // 8
      if (cmd == Cia402Command::kDisableVoltage) return PowerState::kSwitchOnDisabled;  // 9
      if (cmd == Cia402Command::kQuickStop) return PowerState::kQuickStopActive;        // 11
      return cur;
    case PowerState::kQuickStopActive:
      if (cmd == Cia402Command::kDisableVoltage) return PowerState::kSwitchOnDisabled;  // 12
      if (qs_to_operation && cmd == Cia402Command::kEnableOperation)
        return PowerState::kOperationEnabled;  // 16
      return cur;
    case PowerState::kFaultReactionActive:
      return cur;  // leaves by itself (14)
    case PowerState::kFault:
      if (cmd == Cia402Command::kFaultReset) return PowerState::kSwitchOnDisabled;  // 15
      return cur;
    case PowerState::kUnknown:
      return cur;
  }
  return cur;
}

uint16_t controlwordTowardEnabled(PowerState cur, uint16_t prev) noexcept {
  switch (cur) {
    case PowerState::kSwitchOnDisabled:
      return cw::kShutdown;
    case PowerState::kReadyToSwitchOn:
      return cw::kSwitchOnCmd;
    case PowerState::kSwitchedOn:
      return cw::kEnableOperationCmd;
    case PowerState::kOperationEnabled:
      return cw::kEnableOperationCmd;
    case PowerState::kQuickStopActive:
      return cw::kDisableVoltage;  // 12, then the normal sequence
    case PowerState::kFault:
      return (prev & cw::kFaultReset) ? cw::kDisableVoltage : cw::kFaultResetCmd;
    case PowerState::kFaultReactionActive:
    case PowerState::kNotReadyToSwitchOn:
    case PowerState::kUnknown:
      return cw::kDisableVoltage;
  }
  return cw::kDisableVoltage;
}

}  // namespace toro::canopen
