#pragma once
// recording/planner.csv: one row per computed tick, simulation-time values only (lockstep recordings stay
// reproducible). Phases and causes are recorded by their enumerator number (the IDL's order).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "toro/dcm_planner/planner.hpp"

namespace toro::planning {

/// The columns of planner.csv. Start-up only.
std::vector<std::string> recordColumns();

/// One planner.csv row (recordColumns().size() entries) for tick k. Real-time safe.
void fillRecord(std::uint64_t k, const PlannerInput& in, const PlannerOutput& out,
                const PhasePlanner& planner, std::span<double> row) noexcept;

}  // namespace toro::planning
