# dcm_planner configuration of the scenario "chair" (every key is required; unknown keys are errors).
# Until the push/rise phases exist the planner holds the robot where it was at the first valid tick.
version: 1
scenario: chair

# Active contact set published with every command (names: r_sole, l_sole, r_hand, l_hand).
contacts: [r_sole, l_sole, r_hand, l_hand]

# PHASE_STAND once the estimate is valid; hold: CoM reference = the CoM at the first valid tick.
stand:
  mode: hold
