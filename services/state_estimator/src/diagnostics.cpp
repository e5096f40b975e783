#include "toro/state_estimator/diagnostics.hpp"

#include <iterator>

namespace toro::estimation {
namespace {

// In the order fillRecord writes them.
constexpr const char* kColumns[] = {"tick",       "time",        "valid",       "com_x",      "com_y",
                                    "com_z",      "com_vx",      "com_vy",      "com_vz",     "dcm_x",
                                    "dcm_y",      "dcm_z",       "vrp_x",       "vrp_y",      "vrp_z",
                                    "base_x",     "base_y",      "base_z",      "com_meas_x", "com_meas_y",
                                    "com_meas_z", "com_meas_vx", "com_meas_vy", "com_meas_vz"};
static_assert(std::size(kColumns) == kRecordColumns);

}  // namespace

std::vector<std::string> recordColumns() {
  return {std::begin(kColumns), std::end(kColumns)};
}

void fillRecord(const EstimatorRecord& r, std::span<double, kRecordColumns> row) noexcept {
  std::size_t i = 0;
  row[i++] = static_cast<double>(r.tick);
  row[i++] = r.time;
  row[i++] = r.valid ? 1.0 : 0.0;
  for (const Vec3* v : {&r.com, &r.com_velocity, &r.dcm, &r.vrp, &r.base_position, &r.com_measured,
                        &r.com_velocity_measured}) {
    row[i++] = v->x;
    row[i++] = v->y;
    row[i++] = v->z;
  }
}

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

std::string describe(const EstimatorHealth& h, const recording::CsvRecorder* recorder, bool full) {
  std::string s = h.truth_mode ? "TRUTH MODE (diagnosis only); " : "";
  s += h.initialised ? "" : "not initialised; ";
  if (!full)
    return s + "wbc timeouts " + std::to_string(h.wbc_timeouts) + ", rejected " + std::to_string(h.rejected);
  s += "WbcStatus used " + std::to_string(h.wbc_used) + ", waits timed out " +
       std::to_string(h.wbc_timeouts) + "; rejected inputs " + std::to_string(h.rejected);
  if (h.truth_mode) s += "; GroundTruth missing " + std::to_string(h.truth_missing);
  if (recorder) {
    s += "; recorded " + std::to_string(recorder->rows()) + " rows (dropped " +
         std::to_string(recorder->droppedRows()) + ", write errors " +
         std::to_string(recorder->writeErrors()) + ") to " + recorder->path() +
         " (its error against the ground truth: toro_report)";
  }
  return s;
}

}  // namespace toro::estimation
