#pragma once
// Evaluation of the estimator against simulator ground truth, and the per-tick CSV recording
// (<run_dir>/recording/estimator.csv). Knows nothing of DDS.
#include <cstddef>
#include <cstdint>
#include <cstdio>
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

/// One row of the recording. Truth fields are written as "nan" when has_truth is false.
struct EstimatorRecord {
  std::uint64_t tick = 0;
  double time = 0;  // [s]
  bool valid = false;
  Vec3 com, com_velocity, dcm, vrp, base_position;  // estimate [m], [m/s] (CoM: the observer eq. (23)-(24))
  Vec3 com_measured, com_velocity_measured;         // the observer's input: kinematics + IMU [m], [m/s]
  bool has_truth = false;
  Vec3 com_true, com_velocity_true, base_position_true;  // ground truth [m], [m/s]
};

/// CSV recorder with a preallocated buffer: append() formats a row into memory (real-time safe),
/// flush() writes the buffer to the file (blocking: call it between ticks, when flushDue()). The
/// destructor flushes, so nothing is lost on a clean stop.
class EstimatorCsvRecorder {
 public:
  static constexpr std::size_t kMaxRowChars = 800;  // a row is ~33 numbers of at most 24 characters

  /// Creates (truncates) `path` and writes the header line. Throws std::runtime_error naming the path
  /// when the file cannot be opened. flush_rows > 0: rows buffered before flushDue() turns true.
  EstimatorCsvRecorder(const std::string& path, std::size_t flush_rows = 500);
  ~EstimatorCsvRecorder();
  EstimatorCsvRecorder(const EstimatorCsvRecorder&) = delete;
  EstimatorCsvRecorder& operator=(const EstimatorCsvRecorder&) = delete;

  /// Formats one row into the buffer. Real-time safe (snprintf into preallocated memory). A row that
  /// does not fit (flush() not called in time) is dropped and counted.
  void append(const EstimatorRecord& r) noexcept;
  bool flushDue() const noexcept { return buffered_rows_ >= flush_rows_; }
  /// Writes the buffered rows to the file. Blocking; returns false (and counts) on a write error.
  bool flush() noexcept;

  const std::string& path() const noexcept { return path_; }
  std::uint64_t rowsWritten() const noexcept { return rows_written_; }
  std::uint64_t rowsDropped() const noexcept { return rows_dropped_; }
  std::uint64_t writeErrors() const noexcept { return write_errors_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  std::size_t flush_rows_;
  std::size_t buffered_rows_ = 0;
  std::uint64_t rows_written_ = 0, rows_dropped_ = 0, write_errors_ = 0;
};

}  // namespace toro::estimation
