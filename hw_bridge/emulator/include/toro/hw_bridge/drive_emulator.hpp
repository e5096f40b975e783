#pragma once
// drive_emulator: plays the robot's CAN devices on the user-space buses so that hw_bridge can run here
// (what it does is described in hw_bridge/emulator/main.cpp). The fault commands and settings are
// parsed here; the emulator itself runs in runDriveEmulator().
#include <cstdint>
#include <string>
#include <vector>

#include "toro/core/node_options.hpp"
#include "toro_canopen/bus_config.hpp"

namespace toro::hw_bridge {

struct FaultCommand {
  enum Kind { kDriveFault, kHeartbeatStop, kHeartbeatResume, kBusOff, kBusOn } kind = kDriveFault;
  std::size_t bus = 0;
  int node = 0;
  uint16_t code = 0x2310;
  double at_s = 0.0;  // scheduled commands only
  bool done = false;
};

/// Parses "drive_fault BUS NODE [CODE]" etc. Throws std::invalid_argument naming the text and the problem.
FaultCommand parseFault(const std::string& text, const canopen::BusPlan& plan);

struct EmulatorSettings {
  std::string physics;
  bool placeholder = false;
  std::int64_t sync_gather_ns = 3'000'000;
  std::vector<FaultCommand> scheduled;
};

/// The drive_emulator --set settings. Throws std::invalid_argument naming the flag and the problem.
EmulatorSettings emulatorSettingsFrom(const NodeOptions& o, const canopen::BusPlan& plan);

/// Builds the world and the buses of `plan`, then plays the devices until a stop request. Returns the
/// exit code.
int runDriveEmulator(const NodeOptions& o, canopen::BusPlan plan);

}  // namespace toro::hw_bridge
