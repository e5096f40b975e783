#pragma once
// The devices of one bus of the plan, emulated: a Cia402Drive per drive and a CanSensorDevice per
// sensor, with SI-unit access through the plan's scaling. For the drive emulator process:
//
//   BusDeviceSet devices(plan, b);
//   devices.powerOn(bus, now);
//   loop: devices.setJointState(i, q, dq, tau);      // from the simulation
//         devices.service(bus, now, 1ms);            // frames in, answers out, heartbeats
//         tau_i = devices.appliedTorqueNm(i);        // to the simulation (0 unless enabled)
//
// Real-time promise for service()/setJointState()/appliedTorqueNm()/set*Sample(): no allocation, no
// exceptions; service() handles at most 64 x (devices + 1) frames per call and blocks at most `wait`.

#include <chrono>
#include <memory>
#include <vector>

#include "toro_can/can_bus.hpp"
#include "toro_canopen/bus_config.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/sensor_device.hpp"

namespace toro::canopen {

class BusDeviceSet {
 public:
  using Clock = std::chrono::steady_clock;
  /// Start-up: one model per device of plan.buses[busIndex] (throws std::out_of_range on a bad index).
  BusDeviceSet(const BusPlan& plan, std::size_t bus_index);

  /// Power-on of every device (boot-up messages). Real-time safe.
  void powerOn(toro::can::CanBus& bus, Clock::time_point now) noexcept;
  /// Wait at most `wait` for the first frame, process every pending frame through every device, run
  /// the devices' time-driven behaviour and send all answers. Returns frames processed.
  std::size_t service(toro::can::CanBus& bus, Clock::time_point now, std::chrono::nanoseconds wait) noexcept;

  std::size_t driveCount() const noexcept { return drives_.size(); }
  const DriveConfig& driveConfig(std::size_t i) const noexcept { return drive_cfg_[i]; }
  Cia402Drive& drive(std::size_t i) noexcept { return *drives_[i]; }
  /// Joint state in SI units [rad, rad/s, N·m] into the drive's 0x6064 / 0x606C / 0x6077.
  void setJointState(std::size_t i, double q, double dq, double tau_measured) noexcept;
  /// Torque the drive applies now [N·m], joint side (0 unless OperationEnabled).
  double appliedTorqueNm(std::size_t i) const noexcept;

  std::size_t sensorCount() const noexcept { return sensors_.size(); }
  const SensorConfig& sensorConfig(std::size_t i) const noexcept { return sensor_cfg_[i]; }
  CanSensorDevice& sensor(std::size_t i) noexcept { return *sensors_[i]; }
  uint64_t sendFailures() const noexcept { return send_failures_; }

 private:
  void emit(toro::can::CanBus& bus, const OutFrame* out, std::size_t n) noexcept;
  std::vector<DriveConfig> drive_cfg_;
  std::vector<SensorConfig> sensor_cfg_;
  std::vector<std::unique_ptr<Cia402Drive>> drives_;
  std::vector<std::unique_ptr<CanSensorDevice>> sensors_;
  uint64_t send_failures_ = 0;
};

}  // namespace toro::canopen
