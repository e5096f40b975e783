#include <gtest/gtest.h>

#include "toro/dcm_planner/planner.hpp"

using namespace toro::planning;

TEST(DcmPlannerScenario, ContactSetsOfEachScenario) {
  EXPECT_EQ(scenarioContacts("stand"), (std::array<bool, 4>{true, true, false, false}));
  EXPECT_EQ(scenarioContacts("wall"), (std::array<bool, 4>{true, true, true, true}));
  EXPECT_EQ(scenarioContacts("chair"), (std::array<bool, 4>{true, true, true, true}));
  EXPECT_THROW(scenarioContacts("trampoline"), std::invalid_argument);
}

TEST(DcmPlannerScenario, IdlePlannerPublishesNoCoMTask) {
  PhasePlanner p("wall");
  PlannerOutput out;
  out.com_impedance_mask = {true, true, true};
  p.step(PlannerInput{}, out);
  EXPECT_EQ(out.phase, Phase::Idle);
  EXPECT_EQ(out.com_impedance_mask, (std::array<bool, 3>{false, false, false}));
  EXPECT_TRUE(out.active_contacts[2]);
}
