// hw_bridge: the robot's CAN buses on the DDS bus: the bridge core (common/bridge: command checks, the
// sticky safe-mode latch, the realtime 1 kHz loop with the watchdog on the command's header tick, state
// publication, recordings, operator requests) with the CAN back-end (hw_bridge/backend: the CANopen
// master of the bus plan). Realtime only: hardware cannot be stepped.
//
// Bus file: `--config FILE`, default hw_bridge/canopen/config/toro_buses.yaml (transport
// socketcan|userspace is in the file); joint coverage and bus-load check (refused above the limit, exit
// 2). Safe mode (only OP_REARM leaves it): malformed command, command watchdog, DDS deadline, operator
// request, no first command within the start-up timeout, every master fault (SAFE_DRIVE_FAULT). The
// cycle, the safe output and the recordings are described in toro/hw_bridge/hw_backend.hpp.
// SIGINT/SIGTERM: safe-state output for `stop_cycles`, then the drives are disabled and put to NMT
// pre-operational, exit 0.
#include <stdexcept>

#include "toro/bridge/bridge_node.hpp"
#include "toro/hw_bridge/hw_backend.hpp"

int main(int argc, char** argv) {
  return toro::node::runMain("hw_bridge", argc, argv, true, [](const toro::NodeOptions& o) {
    if (o.mode == toro::RunMode::kLockstep) {
      throw std::invalid_argument(
          "--mode lockstep: hw_bridge runs realtime only (hardware cannot be stepped); use --mode realtime");
    }
    const toro::hw_bridge::HwSettings settings = toro::hw_bridge::hwSettingsFrom(o);
    toro::canopen::BusPlan plan = toro::hw_bridge::loadCheckedPlan(o);
    toro::node::Runtime runtime(o);  // the participant first: the devices' timeouts start with the back-end
    toro::hw_bridge::HwBackend backend(std::move(plan), settings, o.run_dir);
    toro::bridge::BridgeNode bridge("hw_bridge", runtime, settings.core, backend);
    return bridge.run();
  });
}
