# dcm_planner configuration of the scenario "hardware_like": the wall scenario's stand-up (wall.yaml
# documents every key) in the paper's hardware experiment (§IV-C): hands on a support, f_perp 50 N.
base: wall.yaml
scenario: hardware_like

standup:
  switch:
    fixed_time: 0.37         # [s] after the command (fixed_time mode; the paper's switch - 0.1 s)
