#pragma once
// The simulator back-end of the bridge core: a sim::Plant (the Bullet world of the scenario, or the
// PLACEHOLDER joint plant for tests of the DDS plumbing only) behind bridge::BridgeBackend. It steps
// the plant once per tick with the output the core decided, starts the pushes scheduled on the
// simulation clock, and gives the ground truth for toro/ground_truth and bridge.csv.
//
// --set keys (sim_bridge): command_timeout_ms, startup_timeout_ms, resend_ms, realtime_max_lag,
// lockstep_command_delay=1|0 (toro/bridge/core.hpp),
// safe_damping, push=T:FX,FY,FZ:DUR[:BODY][;...]|none, plant=bullet|placeholder, and the campaign knobs
// on the simulated world (sim::WorldOverrides; Bullet plant only; the defaults, which the deploy
// profile always passes, change nothing): start_com_dx=M (start CoM x target shift before the IK),
// mass_scale=S and com_offset=DX,DY,DZ (the simulated robot's inertial parameters; the controllers
// keep the URDF's), friction=MU|scenario (ground), sensor_noise=S|config (S x the reference noise).
#include <memory>
#include <string>
#include <vector>

#include "toro/bridge/backend.hpp"
#include "toro/bridge/core.hpp"
#include "toro/core/node_options.hpp"
#include "toro/sim/plant.hpp"

namespace toro::sim {

/// A push scheduled on the simulation clock (--set push=...): deterministic in lockstep, unlike OP_PUSH,
/// whose arrival tick depends on the process timing.
struct ScheduledPush {
  double start_s = 0.0;
  Vec3 force{};
  double duration_s = 0.0;
  std::string body = "pelvis";
  bool done = false;
};

struct SimSettings {
  bridge::CoreSettings core;          // default_damping = safe_damping (20 N m s/rad)
  std::vector<ScheduledPush> pushes;  // in start order
};

/// The sim_bridge --set settings of `o`. Throws std::invalid_argument naming the flag and the problem.
SimSettings simSettingsFrom(const NodeOptions& o);

/// The plant of the run: the Bullet world of --scenario with --config physics and the world knobs, or the
/// placeholder plant (plant=placeholder, which refuses the world knobs). Throws std::invalid_argument
/// for bad input (exit code 2).
std::unique_ptr<Plant> makePlant(const NodeOptions& o);

class SimBackend final : public bridge::BridgeBackend {
 public:
  /// Checks that the plant can push every scheduled push's frame. Start-up.
  SimBackend(std::unique_ptr<Plant> plant, std::vector<ScheduledPush> pushes);

  std::size_t numJoints() const noexcept override { return plant_->numJoints(); }
  double period() const noexcept override { return plant_->period(); }
  bool stepped() const noexcept override { return true; }
  bool skipsMissedCycles() const noexcept override { return true; }
  bool hasGroundTruth() const noexcept override { return plant_->hasGroundTruth(); }
  void appendRecordingColumns(std::vector<std::string>& columns) const override;

  /// Starts the due scheduled pushes, applies `out` (clamped torques, or damping -d*qd within the
  /// limits), records the tick's row (the state it started from, the torque applied, the truth) and
  /// steps the plant one period. Real-time safe.
  void applyOutput(const bridge::TickOutput& out, bridge::BridgeContext& ctx) noexcept override;
  void readState(bridge::SensorReadout& out) const noexcept override { plant_->read(out); }
  double stateTime(std::uint64_t) const noexcept override { return plant_->time(); }
  void readGroundTruth(bridge::GroundTruthReadout& out) const noexcept override {
    plant_->readGroundTruth(out);
  }
  bool push(const std::string& body, const Vec3& force, double duration_s) override {
    return plant_->startPush(body, force, duration_s);
  }

  std::string describe() const { return plant_->describe(); }

 private:
  void startScheduledPushes() noexcept;

  std::unique_ptr<Plant> plant_;
  std::vector<ScheduledPush> pushes_;
  SensorReadout readout_;
  GroundTruthReadout truth_;
  std::vector<double> applied_, truth_row_;
};

}  // namespace toro::sim
