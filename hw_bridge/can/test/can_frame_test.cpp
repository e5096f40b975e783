// Pure frame helpers: lengths, building, filters, error-frame decoding, bit-time model.
#include <gtest/gtest.h>

#include <array>

#include "toro_can/error_frame.hpp"
#include "toro_can/frame.hpp"

using namespace toro::can;

TEST(CanFrame, FdLengthTable) {
  // ISO 11898-1 DLC table: 9..15 -> 12, 16, 20, 24, 32, 48, 64.
  EXPECT_EQ(dlcToLength(9, FrameFormat::kFd), 12);
  EXPECT_EQ(dlcToLength(13, FrameFormat::kFd), 32);
  EXPECT_EQ(dlcToLength(15, FrameFormat::kFd), 64);
  EXPECT_EQ(dlcToLength(15, FrameFormat::kClassic), 8);
  EXPECT_EQ(fdLengthToDlc(48), 14);
  EXPECT_EQ(fdLengthToDlc(13), 0xFF);
  EXPECT_TRUE(isValidFdLength(20));
  EXPECT_FALSE(isValidFdLength(9));
  EXPECT_EQ(fdPaddedLength(9), 12u);
  EXPECT_EQ(fdPaddedLength(33), 48u);
  EXPECT_EQ(fdPaddedLength(65), 0u);
}

TEST(CanFrame, BuildAndValidate) {
  canfd_frame f;
  const std::array<uint8_t, 12> p{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  ASSERT_EQ(buildFrame(0x181, false, p, FrameFormat::kFd, true, f), CanStatus::kOk);
  EXPECT_EQ(f.can_id, 0x181u);
  EXPECT_EQ(f.len, 12);
  EXPECT_EQ(f.flags, CANFD_FDF | CANFD_BRS);
  EXPECT_EQ(f.data[11], 12);
  // 12 bytes cannot go in a classic frame, 0x800 is not an 11-bit id, 9 bytes is no FD length.
  EXPECT_EQ(buildFrame(0x181, false, p, FrameFormat::kClassic, false, f), CanStatus::kBadFrame);
  EXPECT_EQ(buildFrame(0x800, false, std::span(p).first(2), FrameFormat::kClassic, false, f),
            CanStatus::kBadFrame);
  EXPECT_EQ(buildFrame(0x181, false, std::span(p).first(9), FrameFormat::kFd, true, f), CanStatus::kBadFrame);
  ASSERT_EQ(buildFrame(0x1ABCDE, true, std::span(p).first(2), FrameFormat::kClassic, false, f), CanStatus::kOk);
  EXPECT_EQ(f.can_id, 0x1ABCDEu | CAN_EFF_FLAG);
  EXPECT_EQ(validateTxFrame(f, FrameFormat::kClassic), CanStatus::kOk);
  f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  EXPECT_EQ(validateTxFrame(f, FrameFormat::kClassic), CanStatus::kBadFrame);
}

TEST(CanFilter, KernelSemantics) {
  const can_filter tpdo{0x180, 0x780};  // 0x180..0x1FF (TPDO1 of every node)
  EXPECT_TRUE(filterMatches(tpdo, 0x181));
  EXPECT_TRUE(filterMatches(tpdo, 0x1FF));
  EXPECT_FALSE(filterMatches(tpdo, 0x201));
  const can_filter inv{0x180 | CAN_INV_FILTER, 0x780};
  EXPECT_FALSE(filterMatches(inv, 0x181));
  EXPECT_TRUE(filterMatches(inv, 0x201));
  // A mask including CAN_EFF_FLAG separates an extended 0x181 from the standard one.
  const can_filter sffOnly{0x181, CAN_SFF_MASK | CAN_EFF_FLAG};
  EXPECT_TRUE(filterMatches(sffOnly, 0x181));
  EXPECT_FALSE(filterMatches(sffOnly, 0x181 | CAN_EFF_FLAG));

  const std::array<can_filter, 2> set{can_filter{0x181, 0x7FF}, can_filter{0x701, 0x7FF}};
  EXPECT_TRUE(acceptFrame(set, 0, 0x701));
  EXPECT_FALSE(acceptFrame(set, 0, 0x702));
  EXPECT_FALSE(acceptFrame({}, CAN_ERR_MASK, 0x181));  // no filters: no data frames
  // Error frames follow the error mask only.
  EXPECT_TRUE(acceptFrame({}, CAN_ERR_BUSOFF, CAN_ERR_FLAG | CAN_ERR_BUSOFF));
  EXPECT_FALSE(acceptFrame(set, CAN_ERR_CRTL, CAN_ERR_FLAG | CAN_ERR_BUSOFF));
}

namespace {
canfd_frame errFrame(uint32_t cls, std::array<uint8_t, 8> d) {
  canfd_frame f;
  uint8_t raw[CAN_ERR_DLC];
  for (int i = 0; i < 8; ++i) raw[i] = d[i];
  makeErrorFrame(cls, raw, f);
  return f;
}
}  // namespace

TEST(CanErrorFrame, DecodeFields) {
  const canfd_frame f =
      errFrame(CAN_ERR_PROT | CAN_ERR_CNT, {0, 0, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA, 0, 0, 100, 5});
  ErrorFrameInfo info;
  ASSERT_EQ(decodeErrorFrame(f, info), ErrorDecodeStatus::kOk);
  EXPECT_EQ(info.errorClass, CAN_ERR_PROT | CAN_ERR_CNT);
  EXPECT_EQ(info.protocolType, CAN_ERR_PROT_STUFF);
  EXPECT_EQ(info.protocolLocation, CAN_ERR_PROT_LOC_DATA);
  EXPECT_TRUE(info.hasCounters());
  EXPECT_EQ(info.txErrorCount, 100);
  // tx counter 100 >= 96: error-warning.
  EXPECT_EQ(nextBusState(BusState::kErrorActive, info), BusState::kErrorWarning);

  canfd_frame bad = f;
  bad.len = 6;
  EXPECT_EQ(decodeErrorFrame(bad, info), ErrorDecodeStatus::kBadLength);
  canfd_frame data{};
  data.can_id = 0x181;
  EXPECT_EQ(decodeErrorFrame(data, info), ErrorDecodeStatus::kNotAnErrorFrame);
}

TEST(CanErrorFrame, StateTracking) {
  BusStateTracker t;
  ErrorFrameInfo i;
  auto feed = [&](const canfd_frame& f) {
    ASSERT_EQ(decodeErrorFrame(f, i), ErrorDecodeStatus::kOk);
    t.onErrorFrame(i);
  };
  feed(errFrame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(t.state(), BusState::kErrorWarning);
  feed(errFrame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_RX_WARNING, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(t.state(), BusState::kErrorPassive);
  feed(errFrame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_ACTIVE, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(t.state(), BusState::kErrorActive);
  feed(errFrame(CAN_ERR_BUSOFF, {}));
  EXPECT_EQ(t.state(), BusState::kBusOff);
  // A late warning frame must not hide the bus-off.
  feed(errFrame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(t.state(), BusState::kBusOff);
  feed(errFrame(CAN_ERR_RESTARTED, {}));
  EXPECT_EQ(t.state(), BusState::kRestarted);
  EXPECT_EQ(t.busOffCount(), 1u);
  EXPECT_EQ(t.restartCount(), 1u);
  t.acknowledgeRestart();
  EXPECT_EQ(t.state(), BusState::kErrorActive);
  // Counters alone: 130 on rx is error-passive (>= 128).
  feed(errFrame(CAN_ERR_CNT, {0, 0, 0, 0, 0, 0, 3, 130}));
  EXPECT_EQ(t.state(), BusState::kErrorPassive);
  EXPECT_EQ(t.errorFrameCount(), 7u);
}

// Bit counts written out by hand from ISO 11898-1, worst-case stuffing.
TEST(CanBitTime, ClassicFramesMatchHandCount) {
  // 11-bit id, 8 bytes: stuffable SOF..CRC = 1+11+1+1+1+4+64+15 = 98 bits, stuff floor(97/4) = 24,
  // + CRC delim 1 + ACK 1 + ACK delim 1 + EOF 7 + IFS 3 = 13 -> 135 (the classic textbook value).
  EXPECT_EQ(frameBits(false, 8, FrameFormat::kClassic, false).nominalBits, 135u);
  EXPECT_EQ(frameBits(false, 8, FrameFormat::kClassic, false).dataBits, 0u);
  // 0 bytes (SYNC): 34 + floor(33/4) = 8 + 13 = 55.
  EXPECT_EQ(frameBits(false, 0, FrameFormat::kClassic, false).nominalBits, 55u);
  // 29-bit id, 8 bytes: 1+11+1+1+18+1+2+4+64+15 = 118, stuff floor(117/4) = 29, + 13 -> 160.
  EXPECT_EQ(frameBits(true, 8, FrameFormat::kClassic, false).nominalBits, 160u);
}

TEST(CanBitTime, FdFramesMatchHandCount) {
  // 11-bit id, 12 bytes, BRS. Arbitration SOF+ID(11)+RRS+IDE+FDF+res+BRS = 17 bits,
  // dynamic region 17 + ESI + DLC(4) + 96 = 118 bits -> floor(117/4) = 29 stuff bits, 4 of them in
  // the arbitration phase (floor(16/4)). Nominal: 17 + 4 + ACK + ACK delim + EOF 7 + IFS 3 = 33.
  // Data: ESI + DLC 4 + 96 + 25 stuff + stuff count 4 + CRC17 + 6 fixed stuff + CRC delim = 154.
  FrameBits b = frameBits(false, 12, FrameFormat::kFd, true);
  EXPECT_EQ(b.nominalBits, 33u);
  EXPECT_EQ(b.dataBits, 154u);
  // 33 bits at 1 Mbit/s = 33 us, 154 bits at 5 Mbit/s = 30.8 us.
  EXPECT_EQ(frameDuration(b, 1'000'000, 5'000'000).count(), 63'800);
  // 64 bytes: dynamic 534 -> 133 stuff (129 in data), CRC21 + 7 fixed stuff:
  // data = 5 + 512 + 129 + 4 + 21 + 7 + 1 = 679.
  b = frameBits(false, 64, FrameFormat::kFd, true);
  EXPECT_EQ(b.nominalBits, 33u);
  EXPECT_EQ(b.dataBits, 679u);
  // Without BRS everything goes at the nominal rate.
  b = frameBits(false, 64, FrameFormat::kFd, false);
  EXPECT_EQ(b.nominalBits, 712u);
  EXPECT_EQ(b.dataBits, 0u);
}
