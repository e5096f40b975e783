#include "toro/state_estimator/truth_comparison.hpp"

#include <cstdio>

namespace toro::estimation {

EstimatorRecord recordOf(std::uint64_t tick, const EstimateFrame& e) noexcept {
  EstimatorRecord r;
  r.tick = tick;
  r.time = e.time;
  r.valid = e.valid;
  r.com = e.com;
  r.com_velocity = e.com_velocity;
  r.dcm = e.dcm;
  r.vrp = e.vrp;
  r.base_position = e.base_position;
  r.com_measured = e.com_measured;
  r.com_velocity_measured = e.com_velocity_measured;
  return r;
}

void TruthComparison::addTruth(std::uint64_t tick, const Vec3& com, const Vec3& com_velocity,
                               const Vec3& base_position) noexcept {
  truths_.push(TruthSample{tick, com, com_velocity, base_position});
}

void TruthComparison::settle(std::uint64_t newest_tick, bool all) noexcept {
  while (!pending_.empty()) {
    EstimatorRecord& r = pending_.front();
    for (std::size_t i = 0; i < truths_.size() && !r.has_truth; ++i) {
      const TruthSample& t = truths_.at(i);
      if (t.tick != r.tick) continue;
      r.has_truth = true;
      r.com_true = t.com;
      r.com_velocity_true = t.com_velocity;
      r.base_position_true = t.base_position;
    }
    if (!r.has_truth && !all && r.tick + kTruthMatchTicks > newest_tick) break;
    if (r.has_truth && r.valid) errors_.add(r.com, r.com_velocity, r.com_true, r.com_velocity_true);
    if (recorder_) {
      fillRecord(r, row_);
      recorder_->record(row_);
    }
    pending_.pop();
  }
  if (recorder_ && all) recorder_->flush();
}

void estimateFromTruth(StateEstimator& estimator, const SensorFrame& frame, const TruthFrame* truth,
                       bool truth_of_tick, EstimateFrame& out) noexcept {
  if (truth == nullptr) {
    out = EstimateFrame{};
    out.time = frame.time;
    return;
  }
  estimator.stepFromTruth(frame, *truth, out);
  if (!truth_of_tick) out.valid = false;
}

std::string describe(const EstimatorHealth& h, const TruthComparison& c,
                     const recording::CsvRecorder* recorder, bool full) {
  const EstimationErrorStats& errors = c.errors();
  std::string s = h.truth_mode ? "TRUTH MODE (diagnosis only); " : "";
  s += h.initialised ? "" : "not initialised; ";
  if (full) {
    s += errors.summary() + "; WbcStatus used " + std::to_string(h.wbc_used) + ", waits timed out " +
         std::to_string(h.wbc_timeouts) + "; GroundTruth missing " + std::to_string(h.truth_missing) +
         "; rejected inputs " + std::to_string(h.rejected);
    if (recorder) {
      s += "; recorded " + std::to_string(recorder->rows()) + " rows (dropped " +
           std::to_string(recorder->droppedRows()) + ", write errors " +
           std::to_string(recorder->writeErrors()) + ") to " + recorder->path();
    }
    return s;
  }
  char buf[128];
  if (errors.count() > 0) {
    std::snprintf(buf, sizeof buf, "CoM err max %.1f rms %.1f mm, vel max %.1f rms %.1f mm/s; ",
                  1e3 * errors.maxComError(), 1e3 * errors.rmsComError(), 1e3 * errors.maxComVelocityError(),
                  1e3 * errors.rmsComVelocityError());
    s += buf;
  }
  return s + "wbc timeouts " + std::to_string(h.wbc_timeouts) + ", rejected " + std::to_string(h.rejected);
}

}  // namespace toro::estimation
