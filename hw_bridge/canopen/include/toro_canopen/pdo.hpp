#pragma once
// Process data of a torque-controlled CiA 402 drive in cyclic synchronous torque mode (0x6060 = 10):
//   RPDO1 (master -> drive, 0x200 + node, 4 bytes): controlword 0x6040 u16, target torque 0x6071 i16
//   TPDO1 (drive -> master, 0x180 + node, 12 bytes, CAN FD): statusword 0x6041 u16,
//         position actual 0x6064 i32, velocity actual 0x606C i32, torque actual 0x6077 i16
// All little-endian (CiA 301). Scaling between drive units and SI joint units.
// Everything here is allocation-free and exception-free (real-time safe).

#include <cstdint>

#include "toro_can/frame.hpp"

namespace toro::canopen {

using toro::can::FrameFormat;

constexpr std::size_t kRpdoLength = 4;
constexpr std::size_t kTpdoLength = 12;

// Mapping entries (index << 16 | sub << 8 | bit length) as written to 0x1600 / 0x1A00.
constexpr uint32_t kMapControlword = 0x60400010;
constexpr uint32_t kMapTargetTorque = 0x60710010;
constexpr uint32_t kMapStatusword = 0x60410010;
constexpr uint32_t kMapPositionActual = 0x60640020;
constexpr uint32_t kMapVelocityActual = 0x606C0020;
constexpr uint32_t kMapTorqueActual = 0x60770010;

struct DriveRpdo {
  uint16_t controlword = 0;
  int16_t targetTorque = 0;  ///< per mille of rated torque (0x6076)
};
struct DriveTpdo {
  uint16_t statusword = 0;
  int32_t position = 0;  ///< encoder counts
  int32_t velocity = 0;  ///< counts / s
  int16_t torque = 0;    ///< per mille of rated torque
};

/// Encode RPDO1 of `node`. `fmt` Fd sends a 4-byte FD frame with BRS, Classic a 4-byte classic frame.
void encodeRpdo(uint8_t node, const DriveRpdo& p, FrameFormat fmt, canfd_frame& out) noexcept;
/// Decode a TPDO1 payload (length must be exactly 12). False on wrong length.
bool decodeTpdo(const canfd_frame& f, DriveTpdo& out) noexcept;
/// Drive side: decode an RPDO1 payload (length exactly 4).
bool decodeRpdo(const canfd_frame& f, DriveRpdo& out) noexcept;
/// Drive side: encode TPDO1 (always FD: 12 bytes do not fit a classic frame).
void encodeTpdo(uint8_t node, const DriveTpdo& p, canfd_frame& out) noexcept;

/// Unit conversion of one joint. q_joint = sign * (counts - zeroCounts) / countsPerRad,
/// tau_joint = sign * permille / 1000 * ratedTorqueNm.
struct JointScaling {
  double countsPerRad = 1.0;   ///< encoder counts per joint radian (> 0)
  int32_t zeroCounts = 0;      ///< encoder reading at q = 0
  double ratedTorqueNm = 1.0;  ///< joint-side N·m at 1000 per mille (0x6076), > 0
  int sign = 1;                ///< +1 / -1: drive direction vs joint direction

  double positionRad(int32_t counts) const noexcept;
  double velocityRadS(int32_t counts_per_s) const noexcept;
  double torqueNm(int16_t permille) const noexcept;
  /// Rounds to nearest per mille, saturating to the int16 range. `tauNm` must be finite.
  int16_t torquePermille(double tau_nm) const noexcept;
  int32_t positionCounts(double q_rad) const noexcept;     ///< drive side (emulator)
  int32_t velocityCounts(double dq_rad_s) const noexcept;  ///< drive side (emulator)
};

}  // namespace toro::canopen
