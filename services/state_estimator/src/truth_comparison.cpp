#include "toro/state_estimator/truth_comparison.hpp"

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
    if (recorder_) recorder_->append(r);
    pending_.pop();
  }
  if (recorder_ && (all || recorder_->flushDue())) recorder_->flush();
}

}  // namespace toro::estimation
