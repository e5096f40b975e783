#pragma once
// What the sim bridge steps: the robot and its world behind one small interface, so the bridge node does
// not care whether it is the Bullet world or the placeholder plant used before the simulator existed.
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "toro/bridge/readout.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/core/types.hpp"

namespace toro::sim {

using toro::Quat;
using toro::Vec3;
using WrenchReading = toro::Wrench;

/// The readouts are the bridge's (common/bridge): the sim back-end hands them to the bridge core as they are.
using SensorReadout = bridge::SensorReadout;
using GroundTruthReadout = bridge::GroundTruthReadout;

class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::size_t numJoints() const noexcept = 0;
  /// Per-joint effort limits [N·m] (the bridge clamps every torque to them).
  virtual std::span<const double> effortLimits() const noexcept = 0;
  /// Simulated time [s].
  virtual double time() const noexcept = 0;
  /// Control period [s] advanced by one step().
  virtual double period() const noexcept = 0;
  /// Applies `torque` (already checked and clamped, numJoints() long) for one control period.
  /// Real-time path: no allocation, no exceptions.
  virtual void step(std::span<const double> torque) noexcept = 0;
  /// Fills `out` (preallocated with sizeReadout()) with the sensors after the last step. Real-time path.
  virtual void read(SensorReadout& out) const noexcept = 0;
  virtual std::string describe() const = 0;

  /// Whether readGroundTruth() fills anything (the placeholder plant has no truth to give).
  virtual bool hasGroundTruth() const noexcept { return false; }
  /// Simulator truth after the last step. Real-time path.
  virtual void readGroundTruth(GroundTruthReadout& out) const noexcept { out = GroundTruthReadout{}; }
  /// Starts an external push: `force` (world, [N]) at the origin of link `body` for `duration` seconds of
  /// simulated time. Returns false (and applies nothing) for an unknown body or a non-finite/negative
  /// input. Called between ticks on an operator request, not on the per-tick path.
  virtual bool startPush(const std::string& /*body*/, const Vec3& /*force*/, double /*duration*/) {
    return false;
  }

  void sizeReadout(SensorReadout& out) const {
    out.joint_position.assign(numJoints(), 0.0);
    out.joint_velocity.assign(numJoints(), 0.0);
    out.joint_torque.assign(numJoints(), 0.0);
  }
};

}  // namespace toro::sim
