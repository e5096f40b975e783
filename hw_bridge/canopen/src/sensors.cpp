#include "toro_canopen/sensors.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

namespace {
int32_t toFixed(double v, double scale) {
  const double r = std::nearbyint(v / scale);
  if (!(r >= -2147483648.0)) return std::numeric_limits<int32_t>::min();
  if (!(r <= 2147483647.0)) return std::numeric_limits<int32_t>::max();
  return static_cast<int32_t>(r);
}
double fromFixed(const uint8_t* p, double scale) {
  return static_cast<int32_t>(getU32(p)) * scale;
}
bool isDataStd(const canfd_frame& f) {
  return (f.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG | CAN_RTR_FLAG)) == 0;
}
void fdFrame(canid_t id, uint8_t len, canfd_frame& out) {
  std::memset(&out, 0, sizeof(out));
  out.can_id = id;
  out.len = len;
  out.flags = CANFD_FDF | CANFD_BRS;
}
}  // namespace

SensorDecodeStatus decodeImu(const canfd_frame& f, ImuSample& out) noexcept {
  if (!isDataStd(f) || f.len != kImuPdoLength) return SensorDecodeStatus::kBadLength;
  double n2 = 0;
  for (int i = 0; i < 4; ++i) {
    out.quaternion[i] = fromFixed(f.data + 4 * i, kImuQuatScale);
    n2 += out.quaternion[i] * out.quaternion[i];
  }
  for (int i = 0; i < 3; ++i) out.gyro[i] = fromFixed(f.data + 16 + 4 * i, kImuGyroScale);
  for (int i = 0; i < 3; ++i) out.accel[i] = fromFixed(f.data + 28 + 4 * i, kImuAccelScale);
  out.status = getU16(f.data + 40);
  out.sequence = getU16(f.data + 42);
  out.sensorTimeUs = getU32(f.data + 44);
  if (std::fabs(std::sqrt(n2) - 1.0) > 1e-3) return SensorDecodeStatus::kBadQuaternion;
  return SensorDecodeStatus::kOk;
}

void encodeImu(uint8_t node, const ImuSample& s, canfd_frame& out) noexcept {
  fdFrame(tpdoCobId(1, node), kImuPdoLength, out);
  for (int i = 0; i < 4; ++i)
    putU32(out.data + 4 * i, static_cast<uint32_t>(toFixed(s.quaternion[i], kImuQuatScale)));
  for (int i = 0; i < 3; ++i)
    putU32(out.data + 16 + 4 * i, static_cast<uint32_t>(toFixed(s.gyro[i], kImuGyroScale)));
  for (int i = 0; i < 3; ++i)
    putU32(out.data + 28 + 4 * i, static_cast<uint32_t>(toFixed(s.accel[i], kImuAccelScale)));
  putU16(out.data + 40, s.status);
  putU16(out.data + 42, s.sequence);
  putU32(out.data + 44, s.sensorTimeUs);
}

SensorDecodeStatus decodeFt(const canfd_frame& f, FtSample& out) noexcept {
  if (!isDataStd(f) || f.len != kFtPdoLength) return SensorDecodeStatus::kBadLength;
  for (int i = 0; i < 3; ++i) out.force[i] = fromFixed(f.data + 4 * i, kFtForceScale);
  for (int i = 0; i < 3; ++i) out.torque[i] = fromFixed(f.data + 12 + 4 * i, kFtTorqueScale);
  return SensorDecodeStatus::kOk;
}

void encodeFt(uint8_t node, const FtSample& s, canfd_frame& out) noexcept {
  fdFrame(tpdoCobId(1, node), kFtPdoLength, out);
  for (int i = 0; i < 3; ++i)
    putU32(out.data + 4 * i, static_cast<uint32_t>(toFixed(s.force[i], kFtForceScale)));
  for (int i = 0; i < 3; ++i)
    putU32(out.data + 12 + 4 * i, static_cast<uint32_t>(toFixed(s.torque[i], kFtTorqueScale)));
}

}  // namespace toro::canopen
