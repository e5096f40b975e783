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
  EXPECT_EQ(decodeStatusword(0x0000), PS::kNotReadyToSwitchOn);
  EXPECT_EQ(decodeStatusword(0x0250), PS::kSwitchOnDisabled);
  EXPECT_EQ(decodeStatusword(0x0231), PS::kReadyToSwitchOn);
  EXPECT_EQ(decodeStatusword(0x0233), PS::kSwitchedOn);
  EXPECT_EQ(decodeStatusword(0x0237), PS::kOperationEnabled);
  EXPECT_EQ(decodeStatusword(0x0217), PS::kQuickStopActive);
  EXPECT_EQ(decodeStatusword(0x021F), PS::kFaultReactionActive);
  EXPECT_EQ(decodeStatusword(0x0218), PS::kFault);
  EXPECT_EQ(decodeStatusword(0x0001), PS::kUnknown);
  for (PS s : {PS::kNotReadyToSwitchOn, PS::kSwitchOnDisabled, PS::kReadyToSwitchOn, PS::kSwitchedOn,
               PS::kOperationEnabled, PS::kQuickStopActive, PS::kFaultReactionActive, PS::kFault})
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
      {PS::kSwitchOnDisabled, 0x0006, 0x0000, PS::kReadyToSwitchOn, "2 shutdown"},
      {PS::kReadyToSwitchOn, 0x0007, 0x0006, PS::kSwitchedOn, "3 switch on"},
      {PS::kReadyToSwitchOn, 0x000F, 0x0006, PS::kOperationEnabled, "3+4 switch on + enable"},
      {PS::kSwitchedOn, 0x000F, 0x0007, PS::kOperationEnabled, "4 enable operation"},
      {PS::kOperationEnabled, 0x0007, 0x000F, PS::kSwitchedOn, "5 disable operation"},
      {PS::kSwitchedOn, 0x0006, 0x0007, PS::kReadyToSwitchOn, "6 shutdown"},
      {PS::kReadyToSwitchOn, 0x0000, 0x0006, PS::kSwitchOnDisabled, "7 disable voltage"},
      {PS::kReadyToSwitchOn, 0x0002, 0x0006, PS::kSwitchOnDisabled, "7 quick stop"},
      {PS::kOperationEnabled, 0x0006, 0x000F, PS::kReadyToSwitchOn, "8 shutdown"},
      {PS::kOperationEnabled, 0x0000, 0x000F, PS::kSwitchOnDisabled, "9 disable voltage"},
      {PS::kSwitchedOn, 0x0000, 0x0007, PS::kSwitchOnDisabled, "10 disable voltage"},
      {PS::kSwitchedOn, 0x0002, 0x0007, PS::kSwitchOnDisabled, "10 quick stop"},
      {PS::kOperationEnabled, 0x0002, 0x000F, PS::kQuickStopActive, "11 quick stop"},
      {PS::kOperationEnabled, 0x000B, 0x000F, PS::kQuickStopActive, "11 quick stop (bit 3 set, 0xxx x01x)"},
      {PS::kQuickStopActive, 0x0000, 0x0002, PS::kSwitchOnDisabled, "12 disable voltage"},
      {PS::kFault, 0x0080, 0x0000, PS::kSwitchOnDisabled, "15 fault reset (rising edge)"},
      // Commands that must NOT move the state.
      {PS::kSwitchOnDisabled, 0x000F, 0x0000, PS::kSwitchOnDisabled, "enable from switch on disabled"},
      {PS::kSwitchOnDisabled, 0x0007, 0x0000, PS::kSwitchOnDisabled, "switch on from switch on disabled"},
      {PS::kFault, 0x0080, 0x0080, PS::kFault, "fault reset held high: no edge"},
      {PS::kFault, 0x000F, 0x0000, PS::kFault, "enable while faulted"},
      {PS::kFaultReactionActive, 0x0080, 0x0000, PS::kFaultReactionActive,
       "fault reaction is not interruptible"},
      {PS::kQuickStopActive, 0x000F, 0x0002, PS::kQuickStopActive, "16 not allowed with option code < 5"},
      {PS::kOperationEnabled, 0x008F, 0x000F, PS::kOperationEnabled,
       "fault reset outside Fault has no effect"},
      {PS::kNotReadyToSwitchOn, 0x0006, 0x0000, PS::kNotReadyToSwitchOn, "not ready ignores commands"},
  };
  for (const Case& c : cases) EXPECT_EQ(nextPowerState(c.from, c.cw, c.prev), c.to) << c.what;
  EXPECT_EQ(nextPowerState(PS::kQuickStopActive, 0x000F, 0x0002, true), PS::kOperationEnabled)
      << "16 with option 5-8";
}

TEST(CanopenCia402, ControlwordPatterns) {
  EXPECT_EQ(decodeControlword(0x0006, 0), Cia402Command::kShutdown);
  EXPECT_EQ(decodeControlword(0x000E, 0), Cia402Command::kShutdown);  // 0xxx x110: bit 3 don't care
  EXPECT_EQ(decodeControlword(0x0007, 0), Cia402Command::kSwitchOn);
  EXPECT_EQ(decodeControlword(0x000F, 0), Cia402Command::kEnableOperation);
  EXPECT_EQ(decodeControlword(0x0005, 0), Cia402Command::kDisableVoltage);  // 0xxx xx0x
  EXPECT_EQ(decodeControlword(0x0002, 0), Cia402Command::kQuickStop);
  EXPECT_EQ(decodeControlword(0x0080, 0x0000), Cia402Command::kFaultReset);
  EXPECT_EQ(decodeControlword(0x0080, 0x0080), Cia402Command::kNone);
}

TEST(CanopenCia402, MasterSequenceReachesOperationEnabled) {
  auto run = [](PS start, int max_steps) {
    PS s = start;
    uint16_t prev = 0;
    std::vector<uint16_t> sent;
    for (int i = 0; i < max_steps && s != PS::kOperationEnabled; ++i) {
      const uint16_t c = controlwordTowardEnabled(s, prev);
      sent.push_back(c);
      s = nextPowerState(s, c, prev);
      prev = c;
    }
    return std::make_pair(s, sent);
  };
  auto [s1, seq1] = run(PS::kSwitchOnDisabled, 10);
  EXPECT_EQ(s1, PS::kOperationEnabled);
  EXPECT_EQ(seq1, (std::vector<uint16_t>{0x0006, 0x0007, 0x000F}));  // shutdown, switch on, enable
  auto [s2, seq2] = run(PS::kFault, 10);
  EXPECT_EQ(s2, PS::kOperationEnabled);
  EXPECT_EQ(seq2, (std::vector<uint16_t>{0x0080, 0x0006, 0x0007, 0x000F}));  // reset edge first
  auto [s3, seq3] = run(PS::kQuickStopActive, 10);
  EXPECT_EQ(s3, PS::kOperationEnabled);
  EXPECT_EQ(seq3.front(), 0x0000);  // 12 first, then the normal sequence
  // Held fault reset: after 0x80 the master drops bit 7 so that the next reset is an edge again.
  EXPECT_EQ(controlwordTowardEnabled(PS::kFault, 0x0080), 0x0000);
  EXPECT_EQ(controlwordTowardEnabled(PS::kFaultReactionActive, 0x000F), 0x0000);
}
