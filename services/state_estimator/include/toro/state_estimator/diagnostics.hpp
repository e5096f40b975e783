#pragma once
// Evaluation of the estimator against simulator ground truth, and the rows of its per-tick recording
// <run_dir>/recording/estimator.csv (written by recording::CsvRecorder). Knows nothing of DDS.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/core/types.hpp"

namespace toro::estimation {

/// Max and RMS of the CoM position and velocity error norms |x̂ - x_true|, |ẋ̂ - ẋ_true|.
class EstimationErrorStats {
 public:
  /// Adds one tick. com/com_true (3) [m], vel/vel_true (3) [m/s]. Real-time safe.
  void add(const Vec3& com, const Vec3& com_velocity, const Vec3& com_true,
           const Vec3& com_velocity_true) noexcept;
  std::uint64_t count() const noexcept { return n_; }
  double maxComError() const noexcept { return max_pos_; }          // [m]
  double rmsComError() const noexcept;                              // [m]
  double maxComVelocityError() const noexcept { return max_vel_; }  // [m/s]
  double rmsComVelocityError() const noexcept;                      // [m/s]
  /// e.g. "com err max 1.2 rms 0.4 mm, vel err max 3.1 rms 1.0 mm/s (1234 ticks)". Not real-time.
  std::string summary() const;

 private:
  std::uint64_t n_ = 0;
  double max_pos_ = 0, max_vel_ = 0, sum_sq_pos_ = 0, sum_sq_vel_ = 0;
};

/// One row of estimator.csv before it is recorded (truth fields meaningless while has_truth is false).
struct EstimatorRecord {
  std::uint64_t tick = 0;
  double time = 0;  // [s]
  bool valid = false;
  Vec3 com, com_velocity, dcm, vrp, base_position;  // estimate [m], [m/s] (CoM: the observer eq. (23)-(24))
  Vec3 com_measured, com_velocity_measured;         // the observer's input: kinematics + IMU [m], [m/s]
  bool has_truth = false;
  Vec3 com_true, com_velocity_true, base_position_true;  // ground truth [m], [m/s]
};

/// The number of columns of estimator.csv.
inline constexpr std::size_t kRecordColumns = 33;

/// The columns of estimator.csv (kRecordColumns names: tick,time,valid,com_x,...,com_meas_vz). Start-up
/// only.
std::vector<std::string> recordColumns();

/// The estimator.csv row of `r` (valid 1/0; the truth columns NaN without truth). Real-time safe.
void fillRecord(const EstimatorRecord& r, std::span<double, kRecordColumns> row) noexcept;

}  // namespace toro::estimation
