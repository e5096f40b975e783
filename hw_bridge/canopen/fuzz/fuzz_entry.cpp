#include "fuzz_entry.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "toro_can/error_frame.hpp"
#include "toro_canopen/cia301.hpp"
#include "toro_canopen/cia402.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/pdo.hpp"
#include "toro_canopen/sensor_device.hpp"
#include "toro_canopen/sensors.hpp"

namespace toro::canopen::fuzz {

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}

void checkDecoders(const canfd_frame& f) {
  DriveTpdo t;
  if (decodeTpdo(f, t)) {
    canfd_frame g;
    encodeTpdo(static_cast<uint8_t>((f.can_id & 0x7F)), t, g);
    require(std::memcmp(g.data, f.data, kTpdoLength) == 0);
    require(decodeStatusword(t.statusword) ==
                decodeStatusword(encodeStatusword(decodeStatusword(t.statusword))) ||
            decodeStatusword(t.statusword) == PowerState::kUnknown);
  }
  DriveRpdo r;
  if (decodeRpdo(f, r)) {
    canfd_frame g;
    encodeRpdo(1, r, FrameFormat::kFd, g);
    require(std::memcmp(g.data, f.data, kRpdoLength) == 0);
  }
  for (bool fromServer : {false, true}) {
    const SdoMessage m = decodeSdo(f, fromServer);
    if (m.kind == SdoMessage::Kind::kAbort) require(sdoAbortDescription(m.abortCode) != nullptr);
    if (m.expedited) require(m.size >= 1 && m.size <= 4);
    if (m.kind == SdoMessage::Kind::kUploadSegment || m.kind == SdoMessage::Kind::kDownloadSegment)
      require(m.segmentLength <= 7);
  }
  Emergency e;
  if (decodeEmergency(f, e)) {
    canfd_frame g;
    encodeEmergency(e, g);
    require(g.can_id == (f.can_id & CAN_SFF_MASK) && std::memcmp(g.data, f.data, 8) == 0);
  }
  uint8_t node;
  NmtState st;
  if (decodeHeartbeat(f, node, st)) require(isValidNodeId(node));
  NmtCommand cmd;
  if (decodeNmt(f, cmd, node)) require(node <= 127);
  toro::can::ErrorFrameInfo info;
  if (toro::can::decodeErrorFrame(f, info) == toro::can::ErrorDecodeStatus::kOk) {
    const toro::can::BusState s = toro::can::nextBusState(toro::can::BusState::kErrorActive, info);
    require(static_cast<int>(s) <= static_cast<int>(toro::can::BusState::kRestarted));
  }
  ImuSample imu;
  const SensorDecodeStatus is = decodeImu(f, imu);
  if (is == SensorDecodeStatus::kOk) {
    for (double q : imu.quaternion) require(std::isfinite(q) && std::fabs(q) <= 2.0 + 1e-9);
    canfd_frame g;
    encodeImu(1, imu, g);
    require(std::memcmp(g.data, f.data, kImuPdoLength) == 0);
  }
  FtSample ft;
  if (decodeFt(f, ft) == SensorDecodeStatus::kOk) {
    canfd_frame g;
    encodeFt(1, ft, g);
    require(std::memcmp(g.data, f.data, kFtPdoLength) == 0);
  }
  (void)toro::can::frameBits(f, (f.flags & CANFD_FDF) ? FrameFormat::kFd : FrameFormat::kClassic);
}
}  // namespace

int frameFuzzOne(const uint8_t* data, std::size_t size) {
  DriveModelConfig cfg;
  cfg.nodeId = 5;
  Cia402Drive drive(cfg);
  OutFrame out[8];
  auto now = Cia402Drive::Clock::time_point{} + std::chrono::seconds(1);
  drive.powerOn(now, out, 8);
  CanSensorDevice imuDev(SensorDeviceConfig{.nodeId = 5, .type = SensorType::kImu});
  imuDev.powerOn(now, out, 8);
  std::size_t pos = 0;
  int records = 0;
  while (pos + 7 <= size && records < 256) {
    const uint8_t selector = data[pos];
    canfd_frame f;
    std::memset(&f, 0, sizeof(f));
    std::memcpy(&f.can_id, data + pos + 1, 4);
    f.len = data[pos + 5];
    f.flags = data[pos + 6];
    pos += 7;
    const std::size_t n = f.len < CANFD_MAX_DLEN ? f.len : CANFD_MAX_DLEN;
    const std::size_t avail = size - pos < n ? size - pos : n;
    std::memcpy(f.data, data + pos, avail);
    pos += avail;
    ++records;
    checkDecoders(f);
    const FrameFormat fmt = (selector & 1) ? FrameFormat::kFd : FrameFormat::kClassic;
    const std::size_t k = drive.onFrame(f, fmt, now, out, 8);
    require(k <= 8);
    for (std::size_t i = 0; i < k; ++i) require(out[i].frame.len <= CANFD_MAX_DLEN);
    if (selector & 2) now += std::chrono::milliseconds(selector >> 2);
    if (selector & 0x80) drive.injectFault(static_cast<uint16_t>(f.can_id));
    require(drive.tick(now, out, 8) <= 8);
    const std::size_t ks = imuDev.onFrame(f, fmt, now, out, 8);
    require(ks <= 1);
    if (ks == 1 && out[0].format == FrameFormat::kFd) {
      ImuSample back;
      require(decodeImu(out[0].frame, back) != SensorDecodeStatus::kBadLength);
    }
    const int16_t tq = drive.appliedTorquePermille();
    uint32_t maxT = 0;
    drive.readObject(0x6072, 0, maxT);
    require(tq <= static_cast<int32_t>(maxT) && tq >= -static_cast<int32_t>(maxT));
    if (drive.powerState() != PowerState::kOperationEnabled) require(tq == 0);
  }
  return 0;
}

}  // namespace toro::canopen::fuzz
