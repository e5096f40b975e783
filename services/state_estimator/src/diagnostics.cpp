#include "toro/state_estimator/diagnostics.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace toro::estimation {
namespace {

double distance(const Vec3& a, const Vec3& b) noexcept {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

const char* const kHeader =
    "tick,time,valid,com_x,com_y,com_z,com_vx,com_vy,com_vz,true_com_x,true_com_y,true_com_z,"
    "true_com_vx,true_com_vy,true_com_vz,dcm_x,dcm_y,dcm_z,vrp_x,vrp_y,vrp_z,base_x,base_y,base_z,"
    "true_base_x,true_base_y,true_base_z,com_meas_x,com_meas_y,com_meas_z,com_meas_vx,com_meas_vy,com_meas_vz\n";

}  // namespace

void EstimationErrorStats::add(const Vec3& com, const Vec3& com_velocity, const Vec3& com_true,
                               const Vec3& com_velocity_true) noexcept {
  const double ep = distance(com, com_true), ev = distance(com_velocity, com_velocity_true);
  ++n_;
  max_pos_ = std::max(max_pos_, ep);
  max_vel_ = std::max(max_vel_, ev);
  sum_sq_pos_ += ep * ep;
  sum_sq_vel_ += ev * ev;
}

double EstimationErrorStats::rmsComError() const noexcept {
  return n_ == 0 ? 0.0 : std::sqrt(sum_sq_pos_ / static_cast<double>(n_));
}
double EstimationErrorStats::rmsComVelocityError() const noexcept {
  return n_ == 0 ? 0.0 : std::sqrt(sum_sq_vel_ / static_cast<double>(n_));
}

std::string EstimationErrorStats::summary() const {
  if (n_ == 0) return "no ground truth compared";
  char s[160];
  std::snprintf(s, sizeof s, "CoM err max %.2f rms %.2f mm, vel err max %.2f rms %.2f mm/s (%llu ticks)",
                1e3 * max_pos_, 1e3 * rmsComError(), 1e3 * max_vel_, 1e3 * rmsComVelocityError(),
                static_cast<unsigned long long>(n_));
  return s;
}

EstimatorCsvRecorder::EstimatorCsvRecorder(const std::string& path, std::size_t flush_rows)
    : path_(path), flush_rows_(std::max<std::size_t>(flush_rows, 1)) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot open the estimator recording '" + path + "': " + std::strerror(errno));
  }
  // Room for a full flush period plus slack, so a late flush does not drop rows at once.
  buffer_.resize((2 * flush_rows_ + 8) * kMaxRowChars);
  if (std::fputs(kHeader, file_) < 0) ++write_errors_;
}

EstimatorCsvRecorder::~EstimatorCsvRecorder() {
  flush();
  if (file_ != nullptr) std::fclose(file_);
}

void EstimatorCsvRecorder::append(const EstimatorRecord& r) noexcept {
  if (buffer_.size() - used_ < kMaxRowChars) {
    ++rows_dropped_;
    return;
  }
  const double nan = std::nan("");
  const Vec3 nv{nan, nan, nan};
  const Vec3& tc = r.has_truth ? r.com_true : nv;
  const Vec3& tv = r.has_truth ? r.com_velocity_true : nv;
  const Vec3& tb = r.has_truth ? r.base_position_true : nv;
  const int w =
      std::snprintf(buffer_.data() + used_, kMaxRowChars,
                    "%llu,%.6f,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,"
                    "%.9g,%.9g,%.9g,"
                    "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                    static_cast<unsigned long long>(r.tick), r.time, r.valid ? 1 : 0, r.com.x, r.com.y,
                    r.com.z, r.com_velocity.x, r.com_velocity.y, r.com_velocity.z, tc.x, tc.y, tc.z, tv.x,
                    tv.y, tv.z, r.dcm.x, r.dcm.y, r.dcm.z, r.vrp.x, r.vrp.y, r.vrp.z, r.base_position.x,
                    r.base_position.y, r.base_position.z, tb.x, tb.y, tb.z, r.com_measured.x, r.com_measured.y,
                    r.com_measured.z, r.com_velocity_measured.x, r.com_velocity_measured.y,
                    r.com_velocity_measured.z);
  if (w <= 0 || static_cast<std::size_t>(w) >= kMaxRowChars) {
    ++rows_dropped_;
    return;
  }
  used_ += static_cast<std::size_t>(w);
  ++buffered_rows_;
}

bool EstimatorCsvRecorder::flush() noexcept {
  bool ok = true;
  if (file_ != nullptr && used_ > 0) {
    ok = std::fwrite(buffer_.data(), 1, used_, file_) == used_;
    ok = std::fflush(file_) == 0 && ok;
    if (ok) rows_written_ += buffered_rows_;
  }
  if (!ok) ++write_errors_;
  used_ = 0;
  buffered_rows_ = 0;
  return ok;
}

}  // namespace toro::estimation
