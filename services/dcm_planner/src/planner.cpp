#include "toro/dcm_planner/planner.hpp"

#include <stdexcept>

namespace toro::planning {

std::array<bool, kNumContacts> scenarioContacts(const std::string& scenario) {
  if (scenario == "stand") return {true, true, false, false};
  if (scenario == "wall" || scenario == "chair" || scenario == "hardware_like") return {true, true, true, true};
  throw std::invalid_argument("scenario '" + scenario + "' is unknown (stand, wall, chair, hardware_like)");
}

PhasePlanner::PhasePlanner(const std::string& scenario) : contacts_(scenarioContacts(scenario)) {}

void PhasePlanner::step(const PlannerInput& /*in*/, PlannerOutput& out) noexcept {
  out = PlannerOutput{};
  out.phase = Phase::Idle;
  out.active_contacts = contacts_;
}

}  // namespace toro::planning
