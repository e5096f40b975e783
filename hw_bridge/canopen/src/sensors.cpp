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
// n values as consecutive 32-bit fixed-point words of `scale` units, from byte `p` on.
void putFixed(uint8_t* p, const double* v, int n, double scale) {
  for (int i = 0; i < n; ++i) putU32(p + 4 * i, static_cast<uint32_t>(toFixed(v[i], scale)));
}
void getFixed(const uint8_t* p, double* v, int n, double scale) {
  for (int i = 0; i < n; ++i) v[i] = fromFixed(p + 4 * i, scale);
}
void fdFrame(canid_t id, uint8_t len, canfd_frame& out) {
  std::memset(&out, 0, sizeof(out));
  out.can_id = id;
  out.len = len;
  out.flags = CANFD_FDF | CANFD_BRS;
}
}  // namespace

SensorDecodeStatus decodeImu(const canfd_frame& f, ImuSample& out) noexcept {
  if (!isStdDataFrame(f) || f.len != kImuPdoLength) return SensorDecodeStatus::kBadLength;
  double n2 = 0;
  for (int i = 0; i < 4; ++i) {
    out.quaternion[i] = fromFixed(f.data + 4 * i, kImuQuatScale);
    n2 += out.quaternion[i] * out.quaternion[i];
  }
  getFixed(f.data + 16, out.gyro, 3, kImuGyroScale);
  getFixed(f.data + 28, out.accel, 3, kImuAccelScale);
  out.status = getU16(f.data + 40);
  out.sequence = getU16(f.data + 42);
  out.sensorTimeUs = getU32(f.data + 44);
  if (std::fabs(std::sqrt(n2) - 1.0) > 1e-3) return SensorDecodeStatus::kBadQuaternion;
  return SensorDecodeStatus::kOk;
}

void encodeImu(uint8_t node, const ImuSample& s, canfd_frame& out) noexcept {
  fdFrame(tpdoCobId(1, node), kImuPdoLength, out);
  putFixed(out.data, s.quaternion, 4, kImuQuatScale);
  putFixed(out.data + 16, s.gyro, 3, kImuGyroScale);
  putFixed(out.data + 28, s.accel, 3, kImuAccelScale);
  putU16(out.data + 40, s.status);
  putU16(out.data + 42, s.sequence);
  putU32(out.data + 44, s.sensorTimeUs);
}

SensorDecodeStatus decodeFt(const canfd_frame& f, FtSample& out) noexcept {
  if (!isStdDataFrame(f) || f.len != kFtPdoLength) return SensorDecodeStatus::kBadLength;
  getFixed(f.data, out.force, 3, kFtForceScale);
  getFixed(f.data + 12, out.torque, 3, kFtTorqueScale);
  return SensorDecodeStatus::kOk;
}

void encodeFt(uint8_t node, const FtSample& s, canfd_frame& out) noexcept {
  fdFrame(tpdoCobId(1, node), kFtPdoLength, out);
  putFixed(out.data, s.force, 3, kFtForceScale);
  putFixed(out.data + 12, s.torque, 3, kFtTorqueScale);
}

}  // namespace toro::canopen
