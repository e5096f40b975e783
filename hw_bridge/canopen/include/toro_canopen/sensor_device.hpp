#pragma once
// Device side of the IMU and F/T sensors (for the emulator): NMT slave, heartbeat producer, a small
// SDO server (0x1000 device type, 0x1017 heartbeat time, 0x1018:1 vendor id) and the fixed-layout
// TPDO (sensors.hpp) sent on every SYNC while operational.
// Real-time promise: onFrame()/tick()/set*() never allocate or throw.

#include <chrono>
#include <cstdint>

#include "toro_canopen/bus_config.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/sensors.hpp"

namespace toro::canopen {

struct SensorDeviceConfig {
  uint8_t nodeId = 40;
  SensorType type = SensorType::kImu;
  uint32_t deviceType = 0x00000000;  ///< no standard profile (vendor-specific layout, README.md)
  uint32_t vendorId = 0;
};

class CanSensorDevice {
 public:
  using Clock = std::chrono::steady_clock;
  explicit CanSensorDevice(const SensorDeviceConfig& cfg) : cfg_(cfg) {}

  /// Boot-up: pre-operational, boot-up heartbeat.
  std::size_t powerOn(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept;
  std::size_t onFrame(const canfd_frame& f, FrameFormat fmt, Clock::time_point now, OutFrame* out,
                      std::size_t cap) noexcept;
  std::size_t tick(Clock::time_point now, OutFrame* out, std::size_t cap) noexcept;

  void setImu(const ImuSample& s) noexcept { imu_ = s; }
  void setFt(const FtSample& s) noexcept { ft_ = s; }
  void setMuted(bool m) noexcept { muted_ = m; }
  NmtState nmtState() const noexcept { return nmt_; }
  uint16_t heartbeatMs() const noexcept { return heartbeat_ms_; }

 private:
  SensorDeviceConfig cfg_;
  NmtState nmt_ = NmtState::kBootUp;
  uint16_t heartbeat_ms_ = 0;
  Clock::time_point last_heartbeat_{};
  ImuSample imu_;
  FtSample ft_;
  uint16_t sequence_ = 0;
  bool muted_ = false;
};

}  // namespace toro::canopen
