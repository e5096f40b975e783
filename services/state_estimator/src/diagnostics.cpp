#include "toro/state_estimator/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>

namespace toro::estimation {
namespace {

double distance(const Vec3& a, const Vec3& b) noexcept {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

// In the order fillRecord writes them.
constexpr const char* kColumns[] = {
    "tick",        "time",       "valid",       "com_x",       "com_y",       "com_z",       "com_vx",
    "com_vy",      "com_vz",     "true_com_x",  "true_com_y",  "true_com_z",  "true_com_vx", "true_com_vy",
    "true_com_vz", "dcm_x",      "dcm_y",       "dcm_z",       "vrp_x",       "vrp_y",       "vrp_z",
    "base_x",      "base_y",     "base_z",      "true_base_x", "true_base_y", "true_base_z", "com_meas_x",
    "com_meas_y",  "com_meas_z", "com_meas_vx", "com_meas_vy", "com_meas_vz"};
static_assert(std::size(kColumns) == kRecordColumns);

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

std::vector<std::string> recordColumns() {
  return {std::begin(kColumns), std::end(kColumns)};
}

void fillRecord(const EstimatorRecord& r, std::span<double, kRecordColumns> row) noexcept {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Vec3 none{nan, nan, nan};
  const Vec3& tc = r.has_truth ? r.com_true : none;
  const Vec3& tv = r.has_truth ? r.com_velocity_true : none;
  const Vec3& tb = r.has_truth ? r.base_position_true : none;
  std::size_t i = 0;
  row[i++] = static_cast<double>(r.tick);
  row[i++] = r.time;
  row[i++] = r.valid ? 1.0 : 0.0;
  for (const Vec3* v : {&r.com, &r.com_velocity, &tc, &tv, &r.dcm, &r.vrp, &r.base_position, &tb,
                        &r.com_measured, &r.com_velocity_measured}) {
    row[i++] = v->x;
    row[i++] = v->y;
    row[i++] = v->z;
  }
}

}  // namespace toro::estimation
