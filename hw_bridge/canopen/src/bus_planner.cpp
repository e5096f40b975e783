#include "toro_canopen/bus_planner.hpp"

#include <cstdio>

#include "toro_canopen/pdo.hpp"
#include "toro_canopen/sensors.hpp"

namespace toro::canopen {

using toro::can::FrameBits;
using toro::can::frameBits;
using toro::can::FrameFormat;

std::vector<BusLoad> computeBusLoad(const BusPlan& plan) {
  std::vector<BusLoad> out;
  const double cycleUs = 1e6 / plan.rateHz;
  for (const BusDescription& b : plan.buses) {
    BusLoad l;
    l.bus = b.name;
    l.cycleUs = cycleUs;
    double nom = 0, dat = 0;
    auto add = [&](const FrameBits& fb, double per_cycle) {
      nom += fb.nominalBits * per_cycle;
      dat += fb.dataBits * per_cycle;
    };
    const FrameBits sync = frameBits(false, 0, FrameFormat::kClassic, false);
    const FrameBits rpdo = frameBits(false, kRpdoLength, FrameFormat::kFd, true);
    const FrameBits tpdo = frameBits(false, kTpdoLength, FrameFormat::kFd, true);
    const FrameBits imu = frameBits(false, kImuPdoLength, FrameFormat::kFd, true);
    const FrameBits ft = frameBits(false, kFtPdoLength, FrameFormat::kFd, true);
    add(sync, 1);
    add(rpdo, static_cast<double>(b.drives.size()));
    add(tpdo, static_cast<double>(b.drives.size()));
    l.framesPerCycle = 1 + 2 * b.drives.size() + b.sensors.size();
    for (const SensorConfig& s : b.sensors) add(s.type == SensorType::kImu ? imu : ft, 1);
    l.cyclicBitsNominal = nom;
    l.cyclicBitsData = dat;
    // Heartbeats: every device at drive_heartbeat_ms plus the master, amortised per cycle.
    const FrameBits hb = frameBits(false, 1, FrameFormat::kClassic, false);
    const double devices = static_cast<double>(b.drives.size() + b.sensors.size());
    const double cyclesPerDeviceHb = plan.driveHeartbeatMs * 1e3 / cycleUs;
    const double cyclesPerMasterHb = plan.masterHeartbeatMs * 1e3 / cycleUs;
    nom += hb.nominalBits * (devices / cyclesPerDeviceHb + 1.0 / cyclesPerMasterHb);
    l.busTimePerCycleUs = nom * 1e6 / b.nominalBitrate + dat * 1e6 / b.dataBitrate;
    l.load = l.busTimePerCycleUs / cycleUs;
    out.push_back(l);
  }
  return out;
}

std::vector<BusLoad> checkBusLoad(const BusPlan& plan) {
  auto loads = computeBusLoad(plan);
  std::string msg;
  for (std::size_t i = 0; i < loads.size(); ++i) {
    const BusLoad& l = loads[i];
    if (l.load > plan.loadLimit) {
      char buf[512];
      std::snprintf(
          buf, sizeof(buf),
          "bus '%s' load %.1f%% exceeds the limit %.1f%% by %.1f percentage points (%.1f us of %.1f us "
          "per cycle at %.0f Hz, %zu frames/cycle, nominal %u bit/s, data %u bit/s); ",
          l.bus.c_str(), 100 * l.load, 100 * plan.loadLimit, 100 * (l.load - plan.loadLimit),
          l.busTimePerCycleUs, l.cycleUs, plan.rateHz, l.framesPerCycle, plan.buses[i].nominalBitrate,
          plan.buses[i].dataBitrate);
      msg += buf;
    }
  }
  if (!msg.empty()) throw BusConfigError(plan.sourceFile + ": buses: " + msg.substr(0, msg.size() - 2));
  return loads;
}

}  // namespace toro::canopen
