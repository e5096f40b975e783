#include "toro_canopen/cia402.hpp"

namespace toro::canopen {

const char* toString(PowerState s) noexcept {
  switch (s) {
    case PowerState::NotReadyToSwitchOn:
      return "not ready to switch on";
    case PowerState::SwitchOnDisabled:
      return "switch on disabled";
    case PowerState::ReadyToSwitchOn:
      return "ready to switch on";
    case PowerState::SwitchedOn:
      return "switched on";
    case PowerState::OperationEnabled:
      return "operation enabled";
    case PowerState::QuickStopActive:
      return "quick stop active";
    case PowerState::FaultReactionActive:
      return "fault reaction active";
    case PowerState::Fault:
      return "fault";
    case PowerState::Unknown:
      return "unknown";
  }
  return "unknown";
}

PowerState decodeStatusword(uint16_t s) noexcept {
  // CiA 402 table: xxxx xxxx x0xx 0000 etc. (bits 0-3, 5, 6).
  switch (s & 0x004F) {
    case 0x0000:
      return PowerState::NotReadyToSwitchOn;
    case 0x0040:
      return PowerState::SwitchOnDisabled;
    case 0x000F:
      return PowerState::FaultReactionActive;
    case 0x0008:
      return PowerState::Fault;
    default:
      break;
  }
  switch (s & 0x006F) {
    case 0x0021:
      return PowerState::ReadyToSwitchOn;
    case 0x0023:
      return PowerState::SwitchedOn;
    case 0x0027:
      return PowerState::OperationEnabled;
    case 0x0007:
      return PowerState::QuickStopActive;
    default:
      break;
  }
  return PowerState::Unknown;
}

uint16_t encodeStatusword(PowerState s) noexcept {
  using namespace sw;
  switch (s) {
    case PowerState::NotReadyToSwitchOn:
      return 0x0000;
    case PowerState::SwitchOnDisabled:
      return kSwitchOnDisabled;
    case PowerState::ReadyToSwitchOn:
      return kQuickStop | kReadyToSwitchOn;
    case PowerState::SwitchedOn:
      return kQuickStop | kVoltageEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::OperationEnabled:
      return kQuickStop | kVoltageEnabled | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::QuickStopActive:
      return kVoltageEnabled | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::FaultReactionActive:
      return kVoltageEnabled | kFault | kOperationEnabled | kSwitchedOn | kReadyToSwitchOn;
    case PowerState::Fault:
      return kFault;
    case PowerState::Unknown:
      break;
  }
  return 0x0000;
}

Cia402Command decodeControlword(uint16_t c, uint16_t prev) noexcept {
  if ((c & cw::kFaultReset) && !(prev & cw::kFaultReset)) return Cia402Command::FaultReset;
  if (c & cw::kFaultReset) return Cia402Command::None;                // held high: no new command
  if ((c & 0x0002) == 0) return Cia402Command::DisableVoltage;        // 0xxx xx0x
  if ((c & 0x0006) == 0x0002) return Cia402Command::QuickStop;        // 0xxx x01x
  if ((c & 0x0007) == 0x0006) return Cia402Command::Shutdown;         // 0xxx x110
  if ((c & 0x000F) == 0x0007) return Cia402Command::SwitchOn;         // 0xxx 0111 (= disable operation)
  if ((c & 0x000F) == 0x000F) return Cia402Command::EnableOperation;  // 0xxx 1111
  return Cia402Command::None;
}

PowerState nextPowerState(PowerState cur, uint16_t c, uint16_t prev, bool qsToOperation) noexcept {
  const Cia402Command cmd = decodeControlword(c, prev);
  switch (cur) {
    case PowerState::NotReadyToSwitchOn:
      return cur;  // leaves by itself (transition 1)
    case PowerState::SwitchOnDisabled:
      if (cmd == Cia402Command::Shutdown) return PowerState::ReadyToSwitchOn;  // 2
      return cur;
    case PowerState::ReadyToSwitchOn:
      if (cmd == Cia402Command::SwitchOn) return PowerState::SwitchedOn;               // 3
      if (cmd == Cia402Command::EnableOperation) return PowerState::OperationEnabled;  // 3 + 4
      if (cmd == Cia402Command::DisableVoltage || cmd == Cia402Command::QuickStop)
        return PowerState::SwitchOnDisabled;  // 7
      return cur;
    case PowerState::SwitchedOn:
      if (cmd == Cia402Command::EnableOperation) return PowerState::OperationEnabled;  // 4
      if (cmd == Cia402Command::Shutdown) return PowerState::ReadyToSwitchOn;          // 6
      if (cmd == Cia402Command::DisableVoltage || cmd == Cia402Command::QuickStop)
        return PowerState::SwitchOnDisabled;  // 10
      return cur;
    case PowerState::OperationEnabled:
      if (cmd == Cia402Command::SwitchOn) return PowerState::SwitchedOn;              // 5 (disable operation)
      if (cmd == Cia402Command::Shutdown) return PowerState::ReadyToSwitchOn;         // 8
      if (cmd == Cia402Command::DisableVoltage) return PowerState::SwitchOnDisabled;  // 9
      if (cmd == Cia402Command::QuickStop) return PowerState::QuickStopActive;        // 11
      return cur;
    case PowerState::QuickStopActive:
      if (cmd == Cia402Command::DisableVoltage) return PowerState::SwitchOnDisabled;                    // 12
      if (qsToOperation && cmd == Cia402Command::EnableOperation) return PowerState::OperationEnabled;  // 16
      return cur;
    case PowerState::FaultReactionActive:
      return cur;  // leaves by itself (14)
    case PowerState::Fault:
      if (cmd == Cia402Command::FaultReset) return PowerState::SwitchOnDisabled;  // 15
      return cur;
    case PowerState::Unknown:
      return cur;
  }
  return cur;
}

uint16_t controlwordTowardEnabled(PowerState cur, uint16_t prev) noexcept {
  switch (cur) {
    case PowerState::SwitchOnDisabled:
      return cw::kShutdown;
    case PowerState::ReadyToSwitchOn:
      return cw::kSwitchOnCmd;
    case PowerState::SwitchedOn:
      return cw::kEnableOperationCmd;
    case PowerState::OperationEnabled:
      return cw::kEnableOperationCmd;
    case PowerState::QuickStopActive:
      return cw::kDisableVoltage;  // 12, then the normal sequence
    case PowerState::Fault:
      return (prev & cw::kFaultReset) ? cw::kDisableVoltage : cw::kFaultResetCmd;
    case PowerState::FaultReactionActive:
    case PowerState::NotReadyToSwitchOn:
    case PowerState::Unknown:
      return cw::kDisableVoltage;
  }
  return cw::kDisableVoltage;
}

}  // namespace toro::canopen
