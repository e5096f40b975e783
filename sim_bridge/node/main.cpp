// sim_bridge: the simulated robot on the DDS bus: the bridge core (common/bridge: command checks, the
// sticky safe-mode latch, lockstep and realtime timing, state publication, recordings, operator
// requests) with the simulator back-end (sim_bridge/backend) stepping the plant.
//
// Lockstep (default): publishes RobotState(k), steps with JointCommand(k-1), waits for JointCommand(k)
// (lockstep_command_delay=0: waits for JointCommand(k), applies it, steps), re-publishing the waiting
// state every resend period while waiting; realtime: ticks on the
// wall clock at 1 kHz with the watchdog on the command's header tick (toro/bridge/bridge_node.hpp).
// Safe mode steps with damping torques; only OP_REARM leaves it. OP_PUSH pushes a link of the plant.
//
// Plant: the Bullet world of the scenario (`--scenario NAME_OR_FILE`, physics from `--config FILE`, default
// sim_bridge/config/physics.yaml). `--set plant=placeholder` steps the PLACEHOLDER joint plant instead
// (no Bullet, for tests of the DDS plumbing only). The --set keys are listed in toro/sim/sim_backend.hpp.
#include <iostream>

#include "toro/bridge/bridge_node.hpp"
#include "toro/sim/sim_backend.hpp"

int main(int argc, char** argv) {
  return toro::node::runMain("sim_bridge", argc, argv, true, [](const toro::NodeOptions& o) {
    toro::sim::SimSettings settings = toro::sim::simSettingsFrom(o);
    toro::sim::SimBackend backend(toro::sim::makePlant(o), std::move(settings.pushes));
    toro::node::Runtime runtime(o);
    toro::bridge::BridgeNode bridge("sim_bridge", runtime, settings.core, backend);
    std::cerr << "sim_bridge: " << backend.describe() << "; mode " << toString(o.mode) << ", domain "
              << o.domain << "\n";
    return bridge.run();
  });
}
