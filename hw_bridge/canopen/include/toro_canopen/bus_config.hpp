#pragma once
// The robot's CAN bus file (YAML): buses, the drives and sensors on each, joint <-> node mapping,
// scaling and limits, heartbeat / PDO timing, safe-state policy. Start-up only (allocates, throws).

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "toro/core/params.hpp"

#include "toro_can/can_bus.hpp"
#include "toro_canopen/pdo.hpp"

namespace toro::canopen {

/// Thrown for every problem in a bus file; what() names the file, the key and the problem.
using BusConfigError = core::ConfigError;

struct DriveConfig {
  std::string joint;
  uint8_t nodeId = 0;
  JointScaling scaling;
  double torqueLimitNm = 0.0;     ///< |tau| clamp, N·m (> 0)
  double dampingNmsPerRad = 0.0;  ///< safe-state damping gain, N·m·s/rad (>= 0)
};

enum class SensorType : uint8_t { kImu, kForceTorque };
struct SensorConfig {
  std::string name;
  SensorType type = SensorType::kImu;
  uint8_t nodeId = 0;
};

struct BusDescription {
  std::string name;       ///< logical name (right_leg)
  std::string interface;  ///< SocketCAN interface (can0) / user-space bus name
  uint32_t nominalBitrate = 1'000'000;
  uint32_t dataBitrate = 5'000'000;
  std::vector<DriveConfig> drives;
  std::vector<SensorConfig> sensors;
};

enum class SafeStateMode : uint8_t { kDamping, kQuickStop };

struct BusPlan {
  std::string sourceFile;
  double rateHz = 1000.0;
  double loadLimit = 0.70;                ///< fraction of bus time
  uint8_t masterNodeId = 127;             ///< node id of the master's heartbeat
  uint16_t driveHeartbeatMs = 100;        ///< 0x1017 on every device
  uint16_t masterHeartbeatMs = 100;       ///< master's own heartbeat period
  uint16_t driveConsumerTimeoutMs = 300;  ///< 0x1016: drive faults when the master is silent this long
  uint32_t heartbeatTimeoutMs = 300;      ///< master: device heartbeat older than this = loss
  uint32_t pdoTimeoutMs = 5;              ///< master: TPDO older than this = PDO timeout
  uint32_t sdoTimeoutMs = 50;
  uint8_t sdoRetries = 3;          ///< start-up SDO transfers re-sent this often after a timeout
  uint32_t enableTimeoutMs = 500;  ///< power state machine must reach OperationEnabled within
  SafeStateMode safeState = SafeStateMode::kDamping;
  toro::can::BusConfig::Kind transport = toro::can::BusConfig::Kind::kUserSpace;
  std::string runDir;  ///< user-space hub socket dir ("" = abstract namespace)
  /// User-space hubs: frames are delivered in batches at most this often [us] (0 = each one at the end
  /// of its bus time). An emulation granularity: a frame arrives up to this much after its bus time.
  uint32_t userspaceQuantumUs = 0;
  /// hw_bridge: the state of a cycle is the drives' answer to its SYNC, published as soon as it is
  /// complete; the bridge waits for it at most this long after the cycle start [us], a later answer
  /// is published at the next cycle's start. Above the period the cycle stretches until the answer
  /// is complete (user-space buses only, refused on socketcan: emulation on a slow machine).
  uint32_t feedbackWaitUs = 800;
  std::vector<BusDescription> buses;

  std::size_t jointCount() const;
  /// Joint names in plan order (bus by bus, drive by drive): the index space of the master's vectors.
  std::vector<std::string> jointNames() const;
};

/// Parse and validate a bus file. Throws BusConfigError ("<file>: <key>: <problem> (line N)"). A file with
/// `base: OTHER.yaml` (relative to the file) is that plan with the file's keys on top: mappings (`timing`,
/// `drive_defaults`) merged key by key, every other key replaced (e.g. relaxed supervision times for a
/// loaded test machine over the robot's plan).
BusPlan loadBusPlan(const std::string& path);
/// Same, from YAML text; `sourceName` is used in messages (and a `base:` is looked for next to it).
BusPlan parseBusPlan(const std::string& yaml_text, const std::string& source_name);
/// Check that the plan drives exactly `expectedJoints` (every one once, nothing else). Throws
/// BusConfigError naming missing / unknown joints.
void checkJointCoverage(const BusPlan& plan, const std::vector<std::string>& expected_joints);

/// Bus endpoint config for one bus of the plan (transport, name, bitrates).
toro::can::BusConfig makeBusConfig(const BusPlan& plan, std::size_t bus_index);

}  // namespace toro::canopen
