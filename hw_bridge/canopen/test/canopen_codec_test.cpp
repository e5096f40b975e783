// Exact byte layouts against CiA 301 / CiA 402 (expected bytes written from the spec tables),
// round trips, scaling and signs, sensor frame layouts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "toro_canopen/cia301.hpp"
#include "toro_canopen/pdo.hpp"
#include "toro_canopen/sensors.hpp"

using namespace toro::canopen;

namespace {
std::vector<uint8_t> bytes(const canfd_frame& f) {
  return std::vector<uint8_t>(f.data, f.data + f.len);
}
canfd_frame raw(canid_t id, std::vector<uint8_t> d) {
  canfd_frame f{};
  f.can_id = id;
  f.len = static_cast<uint8_t>(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) f.data[i] = d[i];
  return f;
}
using B = std::vector<uint8_t>;
}  // namespace

TEST(CanopenSdo, ExpeditedDownloadBytes) {
  canfd_frame f;
  // CiA 301 initiate download: ccs=1 (001), n = unused bytes, e=1, s=1; index LE, sub, data LE.
  encodeSdoDownloadExpedited(3, 0x6060, 0x00, 10, 1, f);  // 1 byte: 0010 1111 = 0x2F
  EXPECT_EQ(f.can_id, 0x603u);
  EXPECT_EQ(bytes(f), (B{0x2F, 0x60, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00}));
  encodeSdoDownloadExpedited(3, 0x1017, 0x00, 100, 2, f);  // 2 bytes: 0x2B
  EXPECT_EQ(bytes(f), (B{0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
  encodeSdoDownloadExpedited(3, 0x1400, 0x01, 0x80000203u, 4, f);  // 4 bytes: 0x23
  EXPECT_EQ(bytes(f), (B{0x23, 0x00, 0x14, 0x01, 0x03, 0x02, 0x00, 0x80}));
  encodeSdoDownloadExpedited(3, 0x2000, 0x05, 0x00ABCDEF, 3, f);  // 3 bytes: 0x27
  EXPECT_EQ(bytes(f), (B{0x27, 0x00, 0x20, 0x05, 0xEF, 0xCD, 0xAB, 0x00}));
}

TEST(CanopenSdo, UploadAndServerResponsesBytes) {
  canfd_frame f;
  encodeSdoUploadRequest(3, 0x1000, 0, f);  // ccs=2: 0x40
  EXPECT_EQ(f.can_id, 0x603u);
  EXPECT_EQ(bytes(f), (B{0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}));
  encodeSdoUploadExpedited(3, 0x1000, 0, 0x00020192, 4, f);  // scs=2, e=1, s=1, n=0: 0x43
  EXPECT_EQ(f.can_id, 0x583u);
  EXPECT_EQ(bytes(f), (B{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  encodeSdoDownloadAck(3, 0x6060, 0, f);  // scs=3: 0x60
  EXPECT_EQ(bytes(f), (B{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  encodeSdoAbort(3, 0x6060, 0, 0x06090030, true, f);  // cs=4: 0x80, code LE
  EXPECT_EQ(f.can_id, 0x583u);
  EXPECT_EQ(bytes(f), (B{0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
  encodeSdoUploadSegmentedInit(3, 0x1008, 0, 26, f);  // scs=2, e=0, s=1: 0x41, size LE
  EXPECT_EQ(bytes(f), (B{0x41, 0x08, 0x10, 0x00, 0x1A, 0, 0, 0}));
  encodeSdoUploadSegmentRequest(3, false, f);  // ccs=3, t=0: 0x60
  EXPECT_EQ(f.data[0], 0x60);
  encodeSdoUploadSegmentRequest(3, true, f);  // t=1: 0x70
  EXPECT_EQ(f.data[0], 0x70);
  const uint8_t seg[5] = {'d', 'r', 'i', 'v', 'e'};
  encodeSdoUploadSegment(3, true, seg, 5, true, f);  // scs=0, t=1, n=2 unused, c=1: 0001 0101
  EXPECT_EQ(bytes(f), (B{0x15, 'd', 'r', 'i', 'v', 'e', 0, 0}));
}

TEST(CanopenSdo, DecodeServerMessages) {
  SdoMessage m = decodeSdo(raw(0x583, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0, 0, 0}), true);
  EXPECT_EQ(m.kind, SdoMessage::Kind::kUploadInitiateResponse);
  EXPECT_TRUE(m.expedited);
  EXPECT_EQ(m.size, 1u);
  EXPECT_EQ(m.index, 0x6061);
  EXPECT_EQ(m.value(), 10u);
  m = decodeSdo(raw(0x583, {0x4B, 0x17, 0x10, 0x00, 0x34, 0x12, 0xFF, 0xFF}), true);
  EXPECT_EQ(m.size, 2u);
  EXPECT_EQ(m.value(), 0x1234u);  // unused bytes ignored
  m = decodeSdo(raw(0x583, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06}), true);
  EXPECT_EQ(m.kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(m.abortCode, 0x06020000u);
  EXPECT_STREQ(sdoAbortDescription(m.abortCode), "object does not exist in the object dictionary");
  EXPECT_STREQ(sdoAbortDescription(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(sdoAbortDescription(0x12345678), "unknown SDO abort code");
  m = decodeSdo(raw(0x583, {0x0B, 'a', 'b', 'c', 'd', 0, 0, 0}), true);  // t=0, n=5 unused, c=1
  EXPECT_EQ(m.kind, SdoMessage::Kind::kUploadSegment);
  EXPECT_EQ(m.segmentLength, 2);
  EXPECT_TRUE(m.last);
  // Not 8 bytes, or extended id: not an SDO.
  EXPECT_EQ(decodeSdo(raw(0x583, {0x43, 0, 0, 0}), true).kind, SdoMessage::Kind::kInvalid);
  canfd_frame ext = raw(0x583, {0x60, 0, 0, 0, 0, 0, 0, 0});
  ext.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(decodeSdo(ext, true).kind, SdoMessage::Kind::kInvalid);
}

TEST(CanopenNmt, NmtSyncHeartbeatEmergencyBytes) {
  canfd_frame f;
  encodeNmt(NmtCommand::kStart, 5, f);
  EXPECT_EQ(f.can_id, 0x000u);
  EXPECT_EQ(bytes(f), (B{0x01, 0x05}));
  encodeNmt(NmtCommand::kResetCommunication, 0, f);
  EXPECT_EQ(bytes(f), (B{0x82, 0x00}));
  encodeNmt(NmtCommand::kEnterPreOperational, 0, f);
  EXPECT_EQ(f.data[0], 0x80);
  encodeSync(f);
  EXPECT_EQ(f.can_id, 0x080u);
  EXPECT_EQ(f.len, 0);
  encodeHeartbeat(5, NmtState::kOperational, f);
  EXPECT_EQ(f.can_id, 0x705u);
  EXPECT_EQ(bytes(f), (B{0x05}));
  uint8_t node;
  NmtState st;
  ASSERT_TRUE(decodeHeartbeat(raw(0x77F, {0x7F}), node, st));
  EXPECT_EQ(node, 127);
  EXPECT_EQ(st, NmtState::kPreOperational);
  EXPECT_FALSE(decodeHeartbeat(raw(0x705, {0x06}), node, st));  // no such NMT state
  EXPECT_FALSE(decodeHeartbeat(raw(0x700, {0x05}), node, st));  // node 0 does not exist
  Emergency e;
  e.node = 5;
  e.errorCode = 0x2310;  // CiA 402: continuous over-current
  e.errorRegister = 0x03;
  encodeEmergency(e, f);
  EXPECT_EQ(f.can_id, 0x085u);
  EXPECT_EQ(bytes(f), (B{0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
  Emergency d;
  ASSERT_TRUE(decodeEmergency(f, d));
  EXPECT_EQ(d.node, 5);
  EXPECT_EQ(d.errorCode, 0x2310);
}

TEST(CanopenPdo, RpdoTpdoBytes) {
  canfd_frame f;
  // RPDO1 of node 2: controlword 0x000F, target torque -100 per mille (0xFF9C), little-endian.
  encodeRpdo(2, DriveRpdo{0x000F, -100}, FrameFormat::kFd, f);
  EXPECT_EQ(f.can_id, 0x202u);
  EXPECT_EQ(f.flags & CANFD_BRS, CANFD_BRS);
  EXPECT_EQ(bytes(f), (B{0x0F, 0x00, 0x9C, 0xFF}));
  // TPDO1 of node 2: statusword 0x0637, position -2, velocity 0x01020304, torque 500 (0x01F4).
  encodeTpdo(2, DriveTpdo{0x0637, -2, 0x01020304, 500}, f);
  EXPECT_EQ(f.can_id, 0x182u);
  EXPECT_EQ(bytes(f), (B{0x37, 0x06, 0xFE, 0xFF, 0xFF, 0xFF, 0x04, 0x03, 0x02, 0x01, 0xF4, 0x01}));
  DriveTpdo t;
  ASSERT_TRUE(decodeTpdo(f, t));
  EXPECT_EQ(t.statusword, 0x0637);
  EXPECT_EQ(t.position, -2);
  EXPECT_EQ(t.velocity, 0x01020304);
  EXPECT_EQ(t.torque, 500);
  f.len = 8;
  EXPECT_FALSE(decodeTpdo(f, t)) << "a TPDO with the wrong length must be refused";
  DriveRpdo r;
  ASSERT_TRUE(decodeRpdo(raw(0x202, {0x06, 0x00, 0x10, 0x27}), r));
  EXPECT_EQ(r.controlword, 0x0006);
  EXPECT_EQ(r.targetTorque, 10000);
  // Mapping entries as written to 0x1600 / 0x1A00: index << 16 | sub << 8 | bits.
  EXPECT_EQ(kMapControlword, 0x60400010u);
  EXPECT_EQ(kMapPositionActual, 0x60640020u);
}

TEST(CanopenScaling, CountsRadiansTorqueAndSigns) {
  JointScaling s;
  s.countsPerRad = 524288.0 / (2 * M_PI);  // 19-bit per revolution
  s.ratedTorqueNm = 50.0;
  EXPECT_NEAR(s.positionRad(131072), M_PI / 2, 1e-12);  // quarter turn
  EXPECT_NEAR(s.velocityRadS(-524288), -2 * M_PI, 1e-12);
  EXPECT_NEAR(s.torqueNm(1000), 50.0, 1e-12);
  EXPECT_EQ(s.torquePermille(12.5), 250);
  EXPECT_EQ(s.torquePermille(-0.026), -1);  // rounds to nearest: -0.52 per mille
  EXPECT_EQ(s.torquePermille(1e9), 32767);  // saturates instead of wrapping
  EXPECT_EQ(s.torquePermille(-1e9), -32768);
  s.sign = -1;
  s.zeroCounts = 1000;
  EXPECT_NEAR(s.positionRad(1000 + 131072), -M_PI / 2, 1e-12);
  EXPECT_EQ(s.torquePermille(12.5), -250);
  EXPECT_NEAR(s.torqueNm(-250), 12.5, 1e-12);
  EXPECT_EQ(s.positionCounts(-M_PI / 2), 1000 + 131072);
  EXPECT_EQ(s.velocityCounts(1.0), -83443);  // -524288 / 2pi rounded
}

TEST(CanopenSensors, ImuLayoutAndRoundTrip) {
  ImuSample s;
  s.quaternion[0] = 1.0;
  s.gyro[0] = 0.5;
  s.accel[2] = 9.81;
  s.status = 1;
  s.sequence = 0xBEEF;
  s.sensorTimeUs = 0x01020304;
  canfd_frame f;
  encodeImu(40, s, f);
  EXPECT_EQ(f.can_id, 0x180u + 40);
  EXPECT_EQ(f.len, 48);
  const B b = bytes(f);
  EXPECT_EQ((B(b.begin(), b.begin() + 4)), (B{0x00, 0x00, 0x00, 0x40}));        // w = 2^30 * 2^-30
  EXPECT_EQ((B(b.begin() + 16, b.begin() + 20)), (B{0x20, 0xA1, 0x07, 0x00}));  // 500000 urad/s
  EXPECT_EQ((B(b.begin() + 36, b.begin() + 40)), (B{0x08, 0xF8, 0x0E, 0x00}));  // 981000 * 1e-5
  EXPECT_EQ((B(b.begin() + 40, b.end())), (B{0x01, 0x00, 0xEF, 0xBE, 0x04, 0x03, 0x02, 0x01}));
  ImuSample d;
  ASSERT_EQ(decodeImu(f, d), SensorDecodeStatus::kOk);
  EXPECT_NEAR(d.accel[2], 9.81, 1e-5);
  EXPECT_NEAR(d.gyro[0], 0.5, 1e-6);
  EXPECT_EQ(d.sequence, 0xBEEF);
  f.data[3] = 0x20;  // w = 0.5: not a unit quaternion
  EXPECT_EQ(decodeImu(f, d), SensorDecodeStatus::kBadQuaternion);
  f.len = 32;
  EXPECT_EQ(decodeImu(f, d), SensorDecodeStatus::kBadLength);
}

TEST(CanopenSensors, FtLayoutAndRoundTrip) {
  FtSample s;
  s.force[0] = 12.345;
  s.torque[2] = -1.5;
  canfd_frame f;
  encodeFt(41, s, f);
  EXPECT_EQ(f.len, 24);
  const B b = bytes(f);
  EXPECT_EQ((B(b.begin(), b.begin() + 4)), (B{0x39, 0x30, 0x00, 0x00}));        // 12345 mN
  EXPECT_EQ((B(b.begin() + 20, b.begin() + 24)), (B{0x68, 0xC5, 0xFF, 0xFF}));  // -15000 x 0.1 mN·m
  FtSample d;
  ASSERT_EQ(decodeFt(f, d), SensorDecodeStatus::kOk);
  EXPECT_NEAR(d.force[0], 12.345, 1e-9);
  EXPECT_NEAR(d.torque[2], -1.5, 1e-9);
}
