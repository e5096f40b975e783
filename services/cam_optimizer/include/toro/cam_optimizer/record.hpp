#pragma once
// recording/cam.csv: one row per computed tick, simulation-time values only (lockstep recordings are
// bit-reproducible).
#include <span>
#include <string>
#include <vector>

#include <toro/model/model.hpp>

#include "toro/cam_optimizer/optimizer.hpp"

namespace toro::cam {

/// The columns of cam.csv. Start-up only.
std::vector<std::string> recordColumns();

/// Fills one cam.csv row (recordColumns().size() entries) for tick k.
class MotionRecord {
 public:
  /// Looks up the recorded arm joints in `model`. Throws model::ModelError if one is missing.
  explicit MotionRecord(const model::Model& model);
  /// Real-time safe (writes into `row`, which must have recordColumns().size() entries).
  void fill(std::uint64_t k, const MotionInput& in, const MotionOutput& out,
            std::span<double> row) const noexcept;

 private:
  std::array<Eigen::Index, 4> arm_joints_{};  // r/l elbow, r/l shoulder pitch
};

}  // namespace toro::cam
