#pragma once
// The estimator against the simulator's ground truth, tick by tick: each estimate waits (a few ticks at
// most) for the truth of its tick, then its errors are accumulated and its estimator.csv row recorded.
#include <cstdint>

#include "toro/core/ring.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation {

/// The record of a published estimate (truth fields empty).
EstimatorRecord recordOf(std::uint64_t tick, const EstimateFrame& e) noexcept;

class TruthComparison {
 public:
  /// An estimate waits this many ticks for its truth before it is recorded without.
  static constexpr std::uint64_t kTruthMatchTicks = 8;

  /// `recorder` may be nullptr (errors only); kept by pointer, must outlive this.
  explicit TruthComparison(EstimatorCsvRecorder* recorder) noexcept : recorder_(recorder) {}

  /// The truth of one tick. Real-time safe.
  void addTruth(std::uint64_t tick, const Vec3& com, const Vec3& com_velocity,
                const Vec3& base_position) noexcept;
  /// A published estimate. Real-time safe.
  void addEstimate(const EstimatorRecord& r) noexcept { pending_.push(r); }
  /// Pairs the pending estimates with their truth and records them, oldest first, as long as the truth is
  /// there or has had kTruthMatchTicks to come (`all`: every one, at the end). Flushes the recorder when
  /// due — blocking I/O: call it between ticks, off the critical path.
  void settle(std::uint64_t newest_tick, bool all) noexcept;
  const EstimationErrorStats& errors() const noexcept { return errors_; }

 private:
  struct TruthSample {
    std::uint64_t tick = 0;
    Vec3 com, com_velocity, base_position;
  };
  EstimatorCsvRecorder* recorder_;
  Ring<TruthSample, 16> truths_;
  Ring<EstimatorRecord, 16> pending_;
  EstimationErrorStats errors_;
};

}  // namespace toro::estimation
