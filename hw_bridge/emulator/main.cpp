// drive_emulator: plays the robot's CAN devices on the user-space buses so that hw_bridge can run here.
//
// It runs the hub of every bus of the plan (the same bus file as hw_bridge, `--config FILE`), one
// Cia402Drive per drive and one CanSensorDevice per IMU / F/T sensor, backed by the Bullet world of
// the scenario (`--scenario`, physics from `--set physics=FILE`) — the same plant sim_bridge steps.
// The physics is SYNC-driven: once the SYNC of every bus that is not off has arrived (or
// `sync_gather_us`, default 3000, after the first one: a SYNC that never comes), the drives commit
// their synchronous RPDOs, the plant steps one period with the torques they apply, and the TPDOs and
// sensor PDOs go out carrying the state after the step (see step()). Without SYNC the world waits.
// One step per bridge cycle: the buses deliver their SYNCs up to a bus time apart, and
// more on a loaded machine; stepping on a partial set (the former 700 us gather, and a step for every
// further SYNC read from one bus) let the physics run up to one step per bus per cycle ahead of the
// controller, and a late emulator never caught up (five steps per cycle of backlog).
//
// Fault injection: `--set fault=CMD@SECONDS` (repeatable, at emulator wall time since start) and a
// datagram control socket <run_dir>/drive_emulator.ctl taking the same commands as text:
//   drive_fault BUS NODE [CODE]   internal drive fault (EMCY, Fault state), default code 0x2310
//   heartbeat_stop BUS NODE       the node goes silent (cable cut); heartbeat_resume BUS NODE
//   bus_off BUS / bus_on BUS      the bus medium enters / leaves bus-off
// BUS is the bus name (right_leg) or interface (can0); NODE the node id. Fields may be separated by
// spaces or ':' (drive_fault:right_leg:4@2.5). Killing the emulator = just kill the process.
//
// DDS: its health (10 Hz) and, from the Bullet plant, toro/ground_truth after every step with the tick
// of the bridge cycle whose SYNC started it (the RobotState of that tick carries the state after the
// step), for the estimator's truth mode (diagnosis) and tools, as with sim_bridge; no controller may read it. Recording:
// <run_dir>/recording/ground_truth.csv, one row per step: tick (the bridge cycle whose SYNC started the step:
// its RobotState carries the state after the step), time (simulated, after the step), the plant's ground
// truth in sim_bridge's gt_* columns (toro/sim/truth_columns.hpp; toro_report joins them to the bridge's
// recording by tick), the torque every drive applied during the step (tau_applied_<joint>) and the bridge
// tick whose RPDO it was (tau_tick_<joint>: the step's tick, or an earlier one when that bus's SYNC came late
// and the drives held the torque they had committed at their last SYNC, as a CiA 402 drive does).
#include <stdexcept>

#include "toro/hw_bridge/bus_setup.hpp"
#include "toro/hw_bridge/drive_emulator.hpp"
#include "toro/node/runtime.hpp"

int main(int argc, char** argv) {
  return toro::node::runMain("drive_emulator", argc, argv, false, [](const toro::NodeOptions& o) {
    toro::canopen::BusPlan plan;
    try {
      plan = toro::hw_bridge::loadPlanForRun(o.config, o.run_dir);
    } catch (const toro::canopen::BusConfigError& e) {
      throw std::invalid_argument(std::string("drive_emulator: ") + e.what());
    }
    if (plan.buses.size() > 16) throw std::invalid_argument("drive_emulator: at most 16 buses");
    return toro::hw_bridge::runDriveEmulator(o, std::move(plan));
  });
}
