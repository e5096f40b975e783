# dcm_planner configuration of the scenario "chair": the wall scenario's stand-up (wall.yaml documents
# every key) from a seat, hands on the armrests (paper §IV-B2).
base: wall.yaml
scenario: chair

standup:
  switch:
    fixed_time: 0.47         # [s] after the command (fixed_time mode; the paper's switch - 0.1 s)
