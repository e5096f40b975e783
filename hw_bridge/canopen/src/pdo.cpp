#include "toro_canopen/pdo.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "toro_canopen/cia301.hpp"

namespace toro::canopen {

namespace {

template <typename Int>
Int saturateRound(double v) {
  const double r = std::nearbyint(v);
  if (!(r >= static_cast<double>(std::numeric_limits<Int>::min()))) return std::numeric_limits<Int>::min();
  if (!(r <= static_cast<double>(std::numeric_limits<Int>::max()))) return std::numeric_limits<Int>::max();
  return static_cast<Int>(r);
}
}  // namespace

void encodeRpdo(uint8_t node, const DriveRpdo& p, FrameFormat fmt, canfd_frame& out) noexcept {
  std::memset(&out, 0, sizeof(out));
  out.can_id = rpdoCobId(1, node);
  out.len = kRpdoLength;
  if (fmt == FrameFormat::kFd) out.flags = CANFD_FDF | CANFD_BRS;
  putU16(out.data, p.controlword);
  putU16(out.data + 2, static_cast<uint16_t>(p.targetTorque));
}

bool decodeRpdo(const canfd_frame& f, DriveRpdo& out) noexcept {
  if (!isStdDataFrame(f) || f.len != kRpdoLength) return false;
  out.controlword = getU16(f.data);
  out.targetTorque = static_cast<int16_t>(getU16(f.data + 2));
  return true;
}

void encodeTpdo(uint8_t node, const DriveTpdo& p, canfd_frame& out) noexcept {
  std::memset(&out, 0, sizeof(out));
  out.can_id = tpdoCobId(1, node);
  out.len = kTpdoLength;
  out.flags = CANFD_FDF | CANFD_BRS;
  putU16(out.data, p.statusword);
  putU32(out.data + 2, static_cast<uint32_t>(p.position));
  putU32(out.data + 6, static_cast<uint32_t>(p.velocity));
  putU16(out.data + 10, static_cast<uint16_t>(p.torque));
}

bool decodeTpdo(const canfd_frame& f, DriveTpdo& out) noexcept {
  if (!isStdDataFrame(f) || f.len != kTpdoLength) return false;
  out.statusword = getU16(f.data);
  out.position = static_cast<int32_t>(getU32(f.data + 2));
  out.velocity = static_cast<int32_t>(getU32(f.data + 6));
  out.torque = static_cast<int16_t>(getU16(f.data + 10));
  return true;
}

double JointScaling::positionRad(int32_t counts) const noexcept {
  return sign * (static_cast<double>(counts) - static_cast<double>(zeroCounts)) / countsPerRad;
}
double JointScaling::velocityRadS(int32_t cps) const noexcept {
  return sign * static_cast<double>(cps) / countsPerRad;
}
double JointScaling::torqueNm(int16_t permille) const noexcept {
  return sign * static_cast<double>(permille) * 1e-3 * ratedTorqueNm;
}
int16_t JointScaling::torquePermille(double tau_nm) const noexcept {
  return saturateRound<int16_t>(sign * tau_nm / ratedTorqueNm * 1000.0);
}
int32_t JointScaling::positionCounts(double q_rad) const noexcept {
  return saturateRound<int32_t>(sign * q_rad * countsPerRad + static_cast<double>(zeroCounts));
}
int32_t JointScaling::velocityCounts(double dq) const noexcept {
  return saturateRound<int32_t>(sign * dq * countsPerRad);
}

}  // namespace toro::canopen
