// CiA 402 power state machine: statusword decoding, every transition of the table, the master's
// enable sequence, fault reset edge.
#include <gtest/gtest.h>

#include <tuple>
#include <vector>

#include "toro_canopen/cia402.hpp"

using namespace toro::canopen;
using PS = PowerState;

TEST(CanopenCia402, StatuswordPatterns) {
  // Patterns from CiA 402 table "state coding" (bit 4 voltage, bit 9 remote are don't-care).
  EXPECT_EQ(decodeStatusword(0x0000), PS::NotReadyToSwitchOn);
  EXPECT_EQ(decodeStatusword(0x0250), PS::SwitchOnDisabled);
  EXPECT_EQ(decodeStatusword(0x0231), PS::ReadyToSwitchOn);
  EXPECT_EQ(decodeStatusword(0x0233), PS::SwitchedOn);
  EXPECT_EQ(decodeStatusword(0x0237), PS::OperationEnabled);
  EXPECT_EQ(decodeStatusword(0x0217), PS::QuickStopActive);
  EXPECT_EQ(decodeStatusword(0x021F), PS::FaultReactionActive);
  EXPECT_EQ(decodeStatusword(0x0218), PS::Fault);
  EXPECT_EQ(decodeStatusword(0x0001), PS::Unknown);
  for (PS s : {PS::NotReadyToSwitchOn, PS::SwitchOnDisabled, PS::ReadyToSwitchOn, PS::SwitchedOn,
               PS::OperationEnabled, PS::QuickStopActive, PS::FaultReactionActive, PS::Fault})
    EXPECT_EQ(decodeStatusword(encodeStatusword(s)), s) << toString(s);
}

TEST(CanopenCia402, EveryCommandTransition) {
  struct Case {
    PS from;
    uint16_t cw;
    uint16_t prev;
    PS to;
    const char* what;
  };
  const std::vector<Case> cases = {
      {PS::SwitchOnDisabled, 0x0006, 0x0000, PS::ReadyToSwitchOn, "2 shutdown"},
      {PS::ReadyToSwitchOn, 0x0007, 0x0006, PS::SwitchedOn, "3 switch on"},
      {PS::ReadyToSwitchOn, 0x000F, 0x0006, PS::OperationEnabled, "3+4 switch on + enable"},
      {PS::SwitchedOn, 0x000F, 0x0007, PS::OperationEnabled, "4 enable operation"},
      {PS::OperationEnabled, 0x0007, 0x000F, PS::SwitchedOn, "5 disable operation"},
      {PS::SwitchedOn, 0x0006, 0x0007, PS::ReadyToSwitchOn, "6 shutdown"},
      {PS::ReadyToSwitchOn, 0x0000, 0x0006, PS::SwitchOnDisabled, "7 disable voltage"},
      {PS::ReadyToSwitchOn, 0x0002, 0x0006, PS::SwitchOnDisabled, "7 quick stop"},
      {PS::OperationEnabled, 0x0006, 0x000F, PS::ReadyToSwitchOn, "8 shutdown"},
      {PS::OperationEnabled, 0x0000, 0x000F, PS::SwitchOnDisabled, "9 disable voltage"},
      {PS::SwitchedOn, 0x0000, 0x0007, PS::SwitchOnDisabled, "10 disable voltage"},
      {PS::SwitchedOn, 0x0002, 0x0007, PS::SwitchOnDisabled, "10 quick stop"},
      {PS::OperationEnabled, 0x0002, 0x000F, PS::QuickStopActive, "11 quick stop"},
      {PS::OperationEnabled, 0x000B, 0x000F, PS::QuickStopActive, "11 quick stop (bit 3 set, 0xxx x01x)"},
      {PS::QuickStopActive, 0x0000, 0x0002, PS::SwitchOnDisabled, "12 disable voltage"},
      {PS::Fault, 0x0080, 0x0000, PS::SwitchOnDisabled, "15 fault reset (rising edge)"},
      // Commands that must NOT move the state.
      {PS::SwitchOnDisabled, 0x000F, 0x0000, PS::SwitchOnDisabled, "enable from switch on disabled"},
      {PS::SwitchOnDisabled, 0x0007, 0x0000, PS::SwitchOnDisabled, "switch on from switch on disabled"},
      {PS::Fault, 0x0080, 0x0080, PS::Fault, "fault reset held high: no edge"},
      {PS::Fault, 0x000F, 0x0000, PS::Fault, "enable while faulted"},
      {PS::FaultReactionActive, 0x0080, 0x0000, PS::FaultReactionActive,
       "fault reaction is not interruptible"},
      {PS::QuickStopActive, 0x000F, 0x0002, PS::QuickStopActive, "16 not allowed with option code < 5"},
      {PS::OperationEnabled, 0x008F, 0x000F, PS::OperationEnabled, "fault reset outside Fault has no effect"},
      {PS::NotReadyToSwitchOn, 0x0006, 0x0000, PS::NotReadyToSwitchOn, "not ready ignores commands"},
  };
  for (const Case& c : cases) EXPECT_EQ(nextPowerState(c.from, c.cw, c.prev), c.to) << c.what;
  EXPECT_EQ(nextPowerState(PS::QuickStopActive, 0x000F, 0x0002, true), PS::OperationEnabled)
      << "16 with option 5-8";
}

TEST(CanopenCia402, ControlwordPatterns) {
  EXPECT_EQ(decodeControlword(0x0006, 0), Cia402Command::Shutdown);
  EXPECT_EQ(decodeControlword(0x000E, 0), Cia402Command::Shutdown);  // 0xxx x110: bit 3 don't care
  EXPECT_EQ(decodeControlword(0x0007, 0), Cia402Command::SwitchOn);
  EXPECT_EQ(decodeControlword(0x000F, 0), Cia402Command::EnableOperation);
  EXPECT_EQ(decodeControlword(0x0005, 0), Cia402Command::DisableVoltage);  // 0xxx xx0x
  EXPECT_EQ(decodeControlword(0x0002, 0), Cia402Command::QuickStop);
  EXPECT_EQ(decodeControlword(0x0080, 0x0000), Cia402Command::FaultReset);
  EXPECT_EQ(decodeControlword(0x0080, 0x0080), Cia402Command::None);
}

TEST(CanopenCia402, MasterSequenceReachesOperationEnabled) {
  auto run = [](PS start, int maxSteps) {
    PS s = start;
    uint16_t prev = 0;
    std::vector<uint16_t> sent;
    for (int i = 0; i < maxSteps && s != PS::OperationEnabled; ++i) {
      const uint16_t c = controlwordTowardEnabled(s, prev);
      sent.push_back(c);
      s = nextPowerState(s, c, prev);
      prev = c;
    }
    return std::make_pair(s, sent);
  };
  auto [s1, seq1] = run(PS::SwitchOnDisabled, 10);
  EXPECT_EQ(s1, PS::OperationEnabled);
  EXPECT_EQ(seq1, (std::vector<uint16_t>{0x0006, 0x0007, 0x000F}));  // shutdown, switch on, enable
  auto [s2, seq2] = run(PS::Fault, 10);
  EXPECT_EQ(s2, PS::OperationEnabled);
  EXPECT_EQ(seq2, (std::vector<uint16_t>{0x0080, 0x0006, 0x0007, 0x000F}));  // reset edge first
  auto [s3, seq3] = run(PS::QuickStopActive, 10);
  EXPECT_EQ(s3, PS::OperationEnabled);
  EXPECT_EQ(seq3.front(), 0x0000);  // 12 first, then the normal sequence
  // Held fault reset: after 0x80 the master drops bit 7 so that the next reset is an edge again.
  EXPECT_EQ(controlwordTowardEnabled(PS::Fault, 0x0080), 0x0000);
  EXPECT_EQ(controlwordTowardEnabled(PS::FaultReactionActive, 0x000F), 0x0000);
}
