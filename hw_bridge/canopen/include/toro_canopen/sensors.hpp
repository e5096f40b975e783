#pragma once
// IMU and 6-axis force/torque sensors as CANopen devices (layouts documented in README.md).
//   IMU TPDO1: 0x180 + node, CAN FD 48 bytes
//   F/T TPDO1: 0x180 + node, CAN FD 24 bytes
// Allocation-free, exception-free (real-time safe).

#include <cstdint>

#include "toro_can/frame.hpp"

namespace toro::canopen {

constexpr std::size_t kImuPdoLength = 48;
constexpr std::size_t kFtPdoLength = 24;
constexpr double kImuQuatScale = 1.0 / 1073741824.0;  ///< 2^-30 per LSB
constexpr double kImuGyroScale = 1e-6;                ///< rad/s per LSB
constexpr double kImuAccelScale = 1e-5;               ///< m/s^2 per LSB
constexpr double kFtForceScale = 1e-3;                ///< N per LSB
constexpr double kFtTorqueScale = 1e-4;               ///< N·m per LSB

struct ImuSample {
  double quaternion[4]{1, 0, 0, 0};  ///< w, x, y, z (sensor frame in world)
  double gyro[3]{};                  ///< rad/s, sensor frame
  double accel[3]{};                 ///< m/s^2 specific force, sensor frame
  uint16_t status = 0;               ///< bit 0 valid, bit 1 saturated, bit 2 not aligned
  uint16_t sequence = 0;
  uint32_t sensorTimeUs = 0;
};
struct FtSample {
  double force[3]{};   ///< N, sensor frame
  double torque[3]{};  ///< N·m, sensor frame
};

enum class SensorDecodeStatus : uint8_t { kOk, kBadLength, kBadQuaternion };

/// Decode an IMU TPDO. BadQuaternion when |q| is off unit length by more than 1e-3.
SensorDecodeStatus decodeImu(const canfd_frame& f, ImuSample& out) noexcept;
SensorDecodeStatus decodeFt(const canfd_frame& f, FtSample& out) noexcept;
/// Device side (emulator). Values are rounded and saturated to the int32 range.
void encodeImu(uint8_t node, const ImuSample& s, canfd_frame& out) noexcept;
void encodeFt(uint8_t node, const FtSample& s, canfd_frame& out) noexcept;

}  // namespace toro::canopen
