#pragma once
// Bus-load planning: frames per cycle and bus time per bus from the CAN FD bit-time model
// (toro_can/frame.hpp), checked against the plan's load limit at start-up.

#include <string>
#include <vector>

#include "toro_canopen/bus_config.hpp"

namespace toro::canopen {

struct BusLoad {
  std::string bus;
  std::size_t framesPerCycle = 0;  ///< SYNC + RPDOs + TPDOs + sensor PDOs
  double cyclicBitsNominal = 0.0;  ///< per cycle
  double cyclicBitsData = 0.0;     ///< per cycle
  double busTimePerCycleUs = 0.0;  ///< including the amortised heartbeats
  double cycleUs = 0.0;
  double load = 0.0;  ///< busTimePerCycle / cycle
};

/// Load of every bus at plan.rateHz. Per cycle: one SYNC (classic, 0 bytes), one RPDO1 (FD + BRS,
/// 4 bytes) and one TPDO1 (FD + BRS, 12 bytes) per drive, one IMU (48 bytes) / F/T (24 bytes) TPDO per
/// sensor; heartbeats (classic, 1 byte) of every device and the master amortised over their periods.
std::vector<BusLoad> computeBusLoad(const BusPlan& plan);

/// Throws BusConfigError when a bus is above plan.loadLimit, naming the bus, its load and by how many
/// percentage points it is over. Returns the loads otherwise.
std::vector<BusLoad> checkBusLoad(const BusPlan& plan);

}  // namespace toro::canopen
