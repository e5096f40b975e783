// Device-side drive model: SDO server, PDO mapping rules, SYNC-driven PDOs, heartbeat producer and
// consumer, fault injection and EMCY, NMT states.
#include <gtest/gtest.h>

#include <tuple>
#include <vector>

#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/pdo.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;

namespace {

class DriveHarness {
 public:
  explicit DriveHarness(uint8_t node = 5) : drive(makeCfg(node)), node_(node) {
    auto n = drive.powerOn(now, out, 8);
    bootUp.assign(out, out + n);
  }
  static DriveModelConfig makeCfg(uint8_t node) {
    DriveModelConfig c;
    c.nodeId = node;
    c.deviceName = "toro drive emulator v1";  // 22 bytes: 4 segments
    return c;
  }
  std::vector<OutFrame> feed(const canfd_frame& f, FrameFormat fmt = FrameFormat::kClassic) {
    const std::size_t n = drive.onFrame(f, fmt, now, out, 8);
    return std::vector<OutFrame>(out, out + n);
  }
  std::vector<OutFrame> tick() {
    const std::size_t n = drive.tick(now, out, 8);
    return std::vector<OutFrame>(out, out + n);
  }
  SdoMessage download(uint16_t idx, uint8_t sub, uint32_t v, uint8_t size) {
    canfd_frame f;
    encodeSdoDownloadExpedited(node_, idx, sub, v, size, f);
    auto r = feed(f);
    EXPECT_EQ(r.size(), 1u);
    EXPECT_EQ(r.at(0).frame.can_id, sdoTxCobId(node_));
    return decodeSdo(r.at(0).frame, true);
  }
  SdoMessage upload(uint16_t idx, uint8_t sub) {
    canfd_frame f;
    encodeSdoUploadRequest(node_, idx, sub, f);
    auto r = feed(f);
    EXPECT_EQ(r.size(), 1u);
    return decodeSdo(r.at(0).frame, true);
  }
  void configurePdos() {
    for (auto [i, s, v, z] : std::vector<std::tuple<uint16_t, uint8_t, uint32_t, uint8_t>>{
             {0x1400, 1, 0x80000000u | rpdoCobId(1, node_), 4},
             {0x1600, 0, 0, 1},
             {0x1600, 1, kMapControlword, 4},
             {0x1600, 2, kMapTargetTorque, 4},
             {0x1600, 0, 2, 1},
             {0x1400, 2, 1, 1},
             {0x1400, 1, rpdoCobId(1, node_), 4},
             {0x1800, 1, 0x80000000u | tpdoCobId(1, node_), 4},
             {0x1A00, 0, 0, 1},
             {0x1A00, 1, kMapStatusword, 4},
             {0x1A00, 2, kMapPositionActual, 4},
             {0x1A00, 3, kMapVelocityActual, 4},
             {0x1A00, 4, kMapTorqueActual, 4},
             {0x1A00, 0, 4, 1},
             {0x1800, 2, 1, 1},
             {0x1800, 1, tpdoCobId(1, node_), 4},
             {0x6060, 0, 10, 1}})
      ASSERT_EQ(download(i, s, v, z).kind, SdoMessage::Kind::kDownloadInitiateAck)
          << std::hex << i << ":" << int(s);
  }
  void nmt(NmtCommand c) {
    canfd_frame f;
    encodeNmt(c, 0, f);
    feed(f);
  }
  // RPDO then SYNC, like one master cycle. Returns the drive's answers to the SYNC.
  std::vector<OutFrame> cycle(uint16_t cw, int16_t torque) {
    canfd_frame f;
    encodeRpdo(node_, DriveRpdo{cw, torque}, FrameFormat::kFd, f);
    feed(f, FrameFormat::kFd);
    encodeSync(f);
    return feed(f);
  }

  Cia402Drive::Clock::time_point now = Cia402Drive::Clock::time_point{} + 100s;
  Cia402Drive drive;
  OutFrame out[8];
  std::vector<OutFrame> bootUp;

 private:
  uint8_t node_;
};

}  // namespace

TEST(CanopenDriveModel, BootUpAndSdoServer) {
  DriveHarness h;
  ASSERT_EQ(h.bootUp.size(), 1u);
  EXPECT_EQ(h.bootUp[0].frame.can_id, 0x705u);
  EXPECT_EQ(h.bootUp[0].frame.data[0], 0x00);  // boot-up
  EXPECT_EQ(h.drive.nmtState(), NmtState::kPreOperational);
  EXPECT_EQ(h.drive.powerState(), PowerState::kSwitchOnDisabled);
  SdoMessage m = h.upload(0x1000, 0);
  ASSERT_EQ(m.kind, SdoMessage::Kind::kUploadInitiateResponse);
  EXPECT_EQ(m.size, 4u);
  EXPECT_EQ(m.value() & 0xFFFF, 402u);
  EXPECT_EQ(h.download(0x6060, 0, 10, 1).kind, SdoMessage::Kind::kDownloadInitiateAck);
  EXPECT_EQ(h.upload(0x6061, 0).value(), 10u);
  EXPECT_EQ(h.drive.modeOfOperation(), 10);
}

TEST(CanopenDriveModel, SdoAborts) {
  DriveHarness h;
  auto code = [](const SdoMessage& m) { return m.kind == SdoMessage::Kind::kAbort ? m.abortCode : 0u; };
  EXPECT_EQ(code(h.download(0x6060, 0, 8, 1)), 0x06090030u) << "only mode 10 (CST) is supported";
  EXPECT_EQ(code(h.download(0x6041, 0, 1, 2)), 0x06010002u) << "statusword is read-only";
  EXPECT_EQ(code(h.download(0x2000, 0, 1, 1)), 0x06020000u) << "no such object";
  EXPECT_EQ(code(h.upload(0x1018, 7)), 0x06090011u) << "no such sub-index";
  EXPECT_EQ(code(h.download(0x6072, 0, 5, 4)), 0x06070012u) << "4 bytes into a u16";
  // Mapping while the PDO is valid, mapping an unmappable object, too long for classic CAN.
  EXPECT_EQ(code(h.download(0x1600, 1, kMapControlword, 4)), 0x08000022u);
  h.download(0x1400, 1, 0x80000205u, 4);
  h.download(0x1600, 0, 0, 1);
  EXPECT_EQ(code(h.download(0x1600, 1, 0x10170010, 4)), 0x06040041u) << "0x1017 is not mappable";
  EXPECT_EQ(code(h.download(0x1600, 1, 0x60410010, 4)), 0x06040041u) << "statusword is not writable by RPDO";
}

TEST(CanopenDriveModel, SegmentedUploadOfDeviceName) {
  DriveHarness h;
  SdoMessage m = h.upload(0x1008, 0);
  ASSERT_EQ(m.kind, SdoMessage::Kind::kUploadInitiateResponse);
  EXPECT_FALSE(m.expedited);
  EXPECT_EQ(m.size, 22u);
  std::string name;
  bool toggle = false;
  for (int i = 0; i < 10; ++i) {
    canfd_frame f;
    encodeSdoUploadSegmentRequest(5, toggle, f);
    auto r = h.feed(f);
    ASSERT_EQ(r.size(), 1u);
    SdoMessage s = decodeSdo(r[0].frame, true);
    ASSERT_EQ(s.kind, SdoMessage::Kind::kUploadSegment);
    EXPECT_EQ(s.toggle, toggle);
    name.append(reinterpret_cast<const char*>(s.data), s.segmentLength);
    if (s.last) break;
    toggle = !toggle;
  }
  EXPECT_EQ(name, "toro drive emulator v1");
  // Wrong toggle: abort 0x05030000.
  h.upload(0x1008, 0);
  canfd_frame f;
  encodeSdoUploadSegmentRequest(5, true, f);
  auto r = h.feed(f);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(decodeSdo(r[0].frame, true).abortCode, 0x05030000u);
}

TEST(CanopenDriveModel, SyncDrivenPdosAndStateMachine) {
  DriveHarness h;
  h.configurePdos();
  ASSERT_EQ(h.download(0x6072, 0, 1500, 2).kind, SdoMessage::Kind::kDownloadInitiateAck);
  // Pre-operational: RPDO ignored, no TPDO on SYNC.
  EXPECT_TRUE(h.cycle(0x0006, 0).empty());
  EXPECT_EQ(h.drive.powerState(), PowerState::kSwitchOnDisabled);
  h.nmt(NmtCommand::kStart);
  ASSERT_EQ(h.drive.nmtState(), NmtState::kOperational);
  h.drive.setFeedback(-2, 0x01020304, 500);
  auto r = h.cycle(0x0006, 0);  // shutdown
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].frame.can_id, 0x185u);
  EXPECT_EQ(r[0].format, FrameFormat::kFd);
  DriveTpdo t;
  ASSERT_TRUE(decodeTpdo(r[0].frame, t));
  EXPECT_EQ(decodeStatusword(t.statusword), PowerState::kReadyToSwitchOn);
  EXPECT_EQ(t.position, -2);
  EXPECT_EQ(t.velocity, 0x01020304);
  EXPECT_EQ(t.torque, 500);
  h.cycle(0x0007, 0);
  EXPECT_EQ(h.drive.powerState(), PowerState::kSwitchedOn);
  EXPECT_EQ(h.drive.appliedTorquePermille(), 0) << "no torque unless operation enabled";
  h.cycle(0x000F, 1200);
  EXPECT_EQ(h.drive.powerState(), PowerState::kOperationEnabled);
  EXPECT_EQ(h.drive.appliedTorquePermille(), 1200);
  h.cycle(0x000F, -2000);
  EXPECT_EQ(h.drive.appliedTorquePermille(), -1500) << "clamped to 0x6072";
  // RPDO alone does not act before SYNC (synchronous transmission type 1): neither torque nor state.
  canfd_frame f;
  encodeRpdo(5, DriveRpdo{0x000F, 700}, FrameFormat::kFd, f);
  h.feed(f, FrameFormat::kFd);
  EXPECT_EQ(h.drive.appliedTorquePermille(), -1500);
  encodeSync(f);
  h.feed(f);
  EXPECT_EQ(h.drive.appliedTorquePermille(), 700);
  encodeRpdo(5, DriveRpdo{0x0002, 0}, FrameFormat::kFd, f);
  h.feed(f, FrameFormat::kFd);
  EXPECT_EQ(h.drive.powerState(), PowerState::kOperationEnabled);
  encodeSync(f);
  h.feed(f);
  EXPECT_EQ(h.drive.powerState(), PowerState::kQuickStopActive);
  EXPECT_EQ(h.drive.appliedTorquePermille(), 0);
  h.feed(f);  // quick stop option code 2: stop done at the next cycle, then switch on disabled
  EXPECT_EQ(h.drive.powerState(), PowerState::kSwitchOnDisabled);
}

TEST(CanopenDriveModel, FaultInjectionEmergencyAndReset) {
  DriveHarness h;
  h.configurePdos();
  h.nmt(NmtCommand::kStart);
  h.cycle(0x0006, 0);
  h.cycle(0x0007, 0);
  h.cycle(0x000F, 300);
  ASSERT_EQ(h.drive.powerState(), PowerState::kOperationEnabled);
  h.drive.injectFault(0x2310);
  EXPECT_EQ(h.drive.powerState(), PowerState::kFaultReactionActive);  // 13
  EXPECT_EQ(h.drive.appliedTorquePermille(), 0);
  auto r = h.tick();
  EXPECT_EQ(h.drive.powerState(), PowerState::kFault);  // 14
  ASSERT_FALSE(r.empty());
  Emergency e;
  ASSERT_TRUE(decodeEmergency(r[0].frame, e));
  EXPECT_EQ(e.errorCode, 0x2310);
  EXPECT_EQ(e.errorRegister & 1, 1);
  // Enable is refused in Fault; the rising edge of bit 7 resets (15) and reports EMCY 0x0000.
  h.cycle(0x000F, 300);
  EXPECT_EQ(h.drive.powerState(), PowerState::kFault);
  r = h.cycle(0x0080, 0);
  EXPECT_EQ(h.drive.powerState(), PowerState::kSwitchOnDisabled);
  ASSERT_GE(r.size(), 1u);
  ASSERT_TRUE(decodeEmergency(r[0].frame, e));
  EXPECT_EQ(e.errorCode, 0x0000);
}

TEST(CanopenDriveModel, HeartbeatProducerAndConsumer) {
  DriveHarness h;
  h.configurePdos();
  ASSERT_EQ(h.download(0x1017, 0, 100, 2).kind, SdoMessage::Kind::kDownloadInitiateAck);
  ASSERT_EQ(h.download(0x1016, 1, (127u << 16) | 300u, 4).kind, SdoMessage::Kind::kDownloadInitiateAck);
  h.nmt(NmtCommand::kStart);
  h.now += 100ms;
  auto r = h.tick();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].frame.can_id, 0x705u);
  EXPECT_EQ(r[0].frame.data[0], 0x05);
  h.now += 50ms;
  EXPECT_TRUE(h.tick().empty()) << "next heartbeat only after 100 ms";
  // Consumer: armed by the first master heartbeat, fault after 300 ms of silence while enabled.
  canfd_frame hb;
  encodeHeartbeat(127, NmtState::kOperational, hb);
  h.feed(hb);
  h.cycle(0x0006, 0);
  h.cycle(0x0007, 0);
  h.cycle(0x000F, 0);
  ASSERT_EQ(h.drive.powerState(), PowerState::kOperationEnabled);
  h.now += 299ms;
  h.tick();
  EXPECT_EQ(h.drive.powerState(), PowerState::kOperationEnabled);
  h.now += 2ms;
  r = h.tick();
  EXPECT_EQ(h.drive.lastEmergencyCode(), 0x8130);
  EXPECT_TRUE(h.drive.powerState() == PowerState::kFaultReactionActive ||
              h.drive.powerState() == PowerState::kFault);
  bool sawEmcy = false;
  for (auto& o : r) sawEmcy |= o.frame.can_id == 0x085u;
  EXPECT_TRUE(sawEmcy);
}

TEST(CanopenDriveModel, StoppedNodeAnswersNothingButNmt) {
  DriveHarness h;
  h.configurePdos();
  h.nmt(NmtCommand::kStart);
  h.nmt(NmtCommand::kStop);
  EXPECT_EQ(h.drive.nmtState(), NmtState::kStopped);
  canfd_frame f;
  encodeSdoUploadRequest(5, 0x1000, 0, f);
  EXPECT_TRUE(h.feed(f).empty());
  EXPECT_TRUE(h.cycle(0x0006, 0).empty());
  h.nmt(NmtCommand::kResetNode);
  EXPECT_EQ(h.drive.nmtState(), NmtState::kPreOperational);
  uint32_t cob = 0;
  ASSERT_TRUE(h.drive.readObject(0x1800, 1, cob));
  EXPECT_NE(cob & 0x80000000u, 0u) << "reset restores the default (invalid) TPDO";
}
