#include "toro_canopen/bus_emulator.hpp"

#include <cmath>

namespace toro::canopen {

BusDeviceSet::BusDeviceSet(const BusPlan& plan, std::size_t bus_index) {
  const BusDescription& b = plan.buses.at(bus_index);
  for (const DriveConfig& d : b.drives) {
    DriveModelConfig c;
    c.nodeId = d.nodeId;
    c.ratedTorqueMilliNm = static_cast<uint32_t>(std::lround(d.scaling.ratedTorqueNm * 1000.0));
    c.deviceName = "toro-emulated-drive " + d.joint;
    drives_.push_back(std::make_unique<Cia402Drive>(c));
    drive_cfg_.push_back(d);
  }
  for (const SensorConfig& s : b.sensors) {
    sensors_.push_back(
        std::make_unique<CanSensorDevice>(SensorDeviceConfig{.nodeId = s.nodeId, .type = s.type}));
    sensor_cfg_.push_back(s);
  }
}

void BusDeviceSet::emit(toro::can::CanBus& bus, const OutFrame* out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i)
    if (bus.send(out[i].frame, out[i].format) != toro::can::CanStatus::kOk) ++send_failures_;
}

void BusDeviceSet::powerOn(toro::can::CanBus& bus, Clock::time_point now) noexcept {
  OutFrame out[8];
  for (auto& d : drives_) emit(bus, out, d->powerOn(now, out, 8));
  for (auto& s : sensors_) emit(bus, out, s->powerOn(now, out, 8));
}

std::size_t BusDeviceSet::service(toro::can::CanBus& bus, Clock::time_point now,
                                  std::chrono::nanoseconds wait) noexcept {
  OutFrame out[8];
  toro::can::RxFrame rx;
  std::size_t processed = 0;
  const std::size_t budget = 64 * (drives_.size() + sensors_.size() + 1);
  std::chrono::nanoseconds timeout = wait;
  while (processed < budget && bus.receive(rx, timeout) == toro::can::CanStatus::kOk) {
    timeout = std::chrono::nanoseconds{0};
    ++processed;
    if (rx.isError()) continue;
    for (auto& d : drives_) emit(bus, out, d->onFrame(rx.frame, rx.format, now, out, 8));
    for (auto& s : sensors_) emit(bus, out, s->onFrame(rx.frame, rx.format, now, out, 8));
  }
  for (auto& d : drives_) emit(bus, out, d->tick(now, out, 8));
  for (auto& s : sensors_) emit(bus, out, s->tick(now, out, 8));
  return processed;
}

void BusDeviceSet::setJointState(std::size_t i, double q, double dq, double tau) noexcept {
  const JointScaling& s = drive_cfg_[i].scaling;
  drives_[i]->setFeedback(s.positionCounts(q), s.velocityCounts(dq),
                          s.torquePermille(std::isfinite(tau) ? tau : 0.0));
}

double BusDeviceSet::appliedTorqueNm(std::size_t i) const noexcept {
  return drive_cfg_[i].scaling.torqueNm(drives_[i]->appliedTorquePermille());
}

}  // namespace toro::canopen
