# state_estimator configuration of the scenario "hardware_like": the default (estimator.yaml, which
# documents every key) with the stand-up's average CoM height for b = sqrt(dz/g).
base: estimator.yaml

dcm:
  com_height: 0.925  # dz [m]: the average CoM height of the stand-up (paper §II-D): (0.90 start + 0.95 standing) / 2
