#include "toro/sim/sim_backend.hpp"

#include <cstdio>
#include <stdexcept>

#include "toro/bridge/safety.hpp"
#include "toro/sim/truth_columns.hpp"

namespace toro::sim {

SimBackend::SimBackend(std::unique_ptr<Plant> plant, std::vector<ScheduledPush> pushes)
    : plant_(std::move(plant)), pushes_(std::move(pushes)) {
  plant_->sizeReadout(readout_);
  applied_.assign(plant_->numJoints(), 0.0);
  if (plant_->hasGroundTruth()) truth_row_.assign(kGroundTruthColumnCount, 0.0);
  for (const auto& p : pushes_) {
    // A zero push of no duration only checks that the plant can push this frame.
    if (!plant_->startPush(p.body, Vec3{0.0, 0.0, 0.0}, 0.0)) {
      throw std::invalid_argument("--set push: the plant cannot push frame '" + p.body +
                                  "' (no such robot frame, or the placeholder plant)");
    }
  }
}

// Ground truth, contact forces in world axes (environment on robot), comparable with the wbc's.
void SimBackend::appendRecordingColumns(std::vector<std::string>& columns) const {
  if (plant_->hasGroundTruth()) appendGroundTruthColumns(columns);
}

// Starts every scheduled push whose time has come (simulation clock, so lockstep runs are
// reproducible). Real-time safe: bounded by the number of pushes, no allocation.
void SimBackend::startScheduledPushes() noexcept {
  for (auto& p : pushes_) {
    if (p.done || plant_->time() + 1e-9 < p.start_s) continue;
    p.done = true;
    const bool ok = plant_->startPush(p.body, p.force, p.duration_s);
    std::fprintf(stderr, "sim_bridge: scheduled push on '%s' [%g, %g, %g] N for %g s at t = %.3f s %s\n",
                 p.body.c_str(), p.force.x, p.force.y, p.force.z, p.duration_s, plant_->time(),
                 ok ? "started" : "REJECTED");
  }
}

void SimBackend::applyOutput(const bridge::TickOutput& out, bridge::BridgeContext& ctx) noexcept {
  startScheduledPushes();
  plant_->read(readout_);
  if (out.kind == bridge::TickOutput::Kind::kCommand) {
    bridge::clampTorque(out.torque, plant_->effortLimits(), applied_);
  } else {  // the sender's damping gains, or the newest ones (safe_damping before any) in safe mode
    bridge::safeDampingTorque(readout_.joint_velocity, out.damping, plant_->effortLimits(), applied_);
  }
  if (!truth_row_.empty()) {
    plant_->readGroundTruth(truth_);
    writeGroundTruthRow(truth_, truth_row_.data());
  }
  ctx.recordState(plant_->time(), readout_, applied_, truth_row_);
  plant_->step(applied_);
}

}  // namespace toro::sim
