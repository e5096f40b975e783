#pragma once
// The estimator against the simulator's ground truth, tick by tick: each estimate waits (a few ticks at
// most) for the truth of its tick, then its errors are accumulated and its estimator.csv row recorded.
#include <array>
#include <cstdint>
#include <string>

#include "toro/core/ring.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation {

/// The record of a published estimate (truth fields empty).
EstimatorRecord recordOf(std::uint64_t tick, const EstimateFrame& e) noexcept;

class TruthComparison {
 public:
  /// An estimate waits this many ticks for its truth before it is recorded without.
  static constexpr std::uint64_t kTruthMatchTicks = 8;

  /// `recorder` (of recordColumns()) may be nullptr (errors only); kept by pointer, must outlive this.
  explicit TruthComparison(recording::CsvRecorder* recorder) noexcept : recorder_(recorder) {}

  /// The truth of one tick. Real-time safe.
  void addTruth(std::uint64_t tick, const Vec3& com, const Vec3& com_velocity,
                const Vec3& base_position) noexcept;
  /// A published estimate. Real-time safe.
  void addEstimate(const EstimatorRecord& r) noexcept { pending_.push(r); }
  /// Pairs the pending estimates with their truth and records them, oldest first, as long as the truth is
  /// there or has had kTruthMatchTicks to come (`all`: every one, at the end; then the recorder's buffer
  /// is handed to its writer). Real-time safe (the recorder never blocks on I/O).
  void settle(std::uint64_t newest_tick, bool all) noexcept;
  const EstimationErrorStats& errors() const noexcept { return errors_; }

 private:
  struct TruthSample {
    std::uint64_t tick = 0;
    Vec3 com, com_velocity, base_position;
  };
  recording::CsvRecorder* recorder_;
  std::array<double, kRecordColumns> row_{};
  Ring<TruthSample, 16> truths_;
  Ring<EstimatorRecord, 16> pending_;
  EstimationErrorStats errors_;
};

/// TRUTH MODE (diagnosis only): the estimate of a tick from the simulator's truth. `truth` nullptr (none
/// arrived yet): an invalid, empty estimate; a truth that is not of this tick (`truth_of_tick` false): the
/// estimate is computed but marked invalid (a stale truth is no estimate). Real-time safe.
void estimateFromTruth(StateEstimator& estimator, const SensorFrame& frame, const TruthFrame* truth,
                       bool truth_of_tick, EstimateFrame& out) noexcept;

/// What the estimator process reports about itself (health message and final report).
struct EstimatorHealth {
  bool truth_mode = false;
  bool initialised = false;
  std::uint64_t wbc_used = 0;       ///< ticks whose WbcStatus fed the observer
  std::uint64_t wbc_timeouts = 0;   ///< lockstep waits for a WbcStatus that ran out
  std::uint64_t truth_missing = 0;  ///< ticks without the truth of their tick (truth mode)
  std::uint64_t rejected = 0;       ///< RobotStates the estimator rejected
};
/// The health message (short) or the final report (`full`: every count, the recording's rows recorded
/// and dropped, its path). Not real-time: call it at the health rate.
std::string describe(const EstimatorHealth& h, const TruthComparison& c,
                     const recording::CsvRecorder* recorder, bool full);

}  // namespace toro::estimation
