#include "toro_canopen/cia402.hpp"

namespace toro::canopen {

const char* toString(PowerState s) noexcept {
  switch (s) {
    case PowerState::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case PowerState::kSwitchOnDisabled:
      return "switch on disabled";
    case PowerState::kReadyToSwitchOn:
      return "ready to switch on";
    case PowerState::kSwitchedOn:
      return "switched on";
    case PowerState::kOperationEnabled:
      return "operation enabled";
    case PowerState::kQuickStopActive:
      return "quick stop active";
    case PowerState::kFaultReactionActive:
      return "fault reaction active";
    case PowerState::kFault:
      return "fault";
    case PowerState::kUnknown:
      return "unknown";
  }
  return "unknown";
}

PowerState decodeStatusword(uint16_t s) noexcept {
  // CiA 402 table: xxxx xxxx x0xx 0000 etc. (bits 0-3, 5, 6).
  switch (s & 0x004F) {
    case 0x0000:
      return PowerState::kNotReadyToSwitchOn;
    case 0x0040:
      return PowerState::kSwitchOnDisabled;
    case 0x000F:
      return PowerState::kFaultReactionActive;
    case 0x0008:
      return PowerState::kFault;
    default:
      break;
  }
  switch (s & 0x006F) {
    case 0x0021:
      return PowerState::kReadyToSwitchOn;
    case 0x0023:
      return PowerState::kSwitchedOn;
    case 0x0027:
      return PowerState::kOperationEnabled;
    case 0x0007:
      return PowerState::kQuickStopActive;
    default:
      break;
  }
  return PowerState::kUnknown;
}

uint16_t encodeStatusword(PowerState s) noexcept {
  using namespace sw;
  switch (s) {
    case PowerState::kNotReadyToSwitchOn:
      return 0x0000;
    case PowerState::kSwitchOnDisabled:
      return kSwitchOnDisabled;
    case PowerState::kReadyToSwitchOn:
      return kQuickStop | kReadyToSwitchOn;
    case PowerState::kSwitchedOn:
      return kQuickStop | kVoltageEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::kOperationEnabled:
      return kQuickStop | kVoltageEnabled | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::kQuickStopActive:
      return kVoltageEnabled | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::kFaultReactionActive:
      return kVoltageEnabled | kFault | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::kFault:
      return kFault;
    case PowerState::kUnknown:
      break;
  }
  return 0x0000;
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
