#pragma once
// The rows of the estimator's per-tick recording <run_dir>/recording/estimator.csv (written by
// recording::CsvRecorder) and its health message. Knows nothing of DDS.
//
// The estimate is compared with the simulator's ground truth offline, not here: bridge.csv (or a CAN run's
// ground_truth.csv) records the truth of every tick and toro_report joins it with estimator.csv by tick
// (summary.json "estimator"). Taking toro/ground_truth in the estimator cost every tick one more sample
// to receive (~7 us of its CPU, and the bridge's sending it) for a figure the recordings already give.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/core/types.hpp"
#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/estimator.hpp"

namespace toro::estimation {

/// One row of estimator.csv before it is recorded.
struct EstimatorRecord {
  std::uint64_t tick = 0;
  double time = 0;  // [s]
  bool valid = false;
  Vec3 com, com_velocity, dcm, vrp, base_position;  // estimate [m], [m/s] (CoM: the observer eq. (23)-(24))
  Vec3 com_measured, com_velocity_measured;         // the observer's input: kinematics + IMU [m], [m/s]
};

/// The number of columns of estimator.csv.
inline constexpr std::size_t kRecordColumns = 24;

/// The columns of estimator.csv (kRecordColumns names: tick,time,valid,com_x,...,com_meas_vz). Start-up
/// only.
std::vector<std::string> recordColumns();

/// The estimator.csv row of `r` (valid 1/0). Real-time safe.
void fillRecord(const EstimatorRecord& r, std::span<double, kRecordColumns> row) noexcept;

/// The record of a published estimate. Real-time safe.
EstimatorRecord recordOf(std::uint64_t tick, const EstimateFrame& e) noexcept;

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
/// and dropped, its path; `recorder` may be nullptr). Not real-time: call it at the health rate.
std::string describe(const EstimatorHealth& h, const recording::CsvRecorder* recorder, bool full);

}  // namespace toro::estimation
