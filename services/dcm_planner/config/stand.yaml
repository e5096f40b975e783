# dcm_planner configuration of the scenario "stand" (every key is required; unknown keys are errors).
# The node reads config/<scenario>.yaml (or --config FILE).
version: 1
scenario: stand

# Active contact set published with every command (names: r_sole, l_sole, r_hand, l_hand).
contacts: [r_sole, l_sole]

# PHASE_STAND once the estimate is valid.
#   transition: quintic CoM reference from the CoM at the first valid tick to the target;
#   hold:       hold the CoM at the first valid tick.
stand:
  mode: transition
  target_xy: [0.0, 0.0]    # [m] CoM target x, y in {I}: the middle of the feet
  target_height: 0.0       # [m] CoM target height; 0 = the CoM height at the first valid tick
  transition_time: 1.0     # [s] duration of the quintic (> 0)
