# state_estimator configuration of the scenario "wall": the default (estimator.yaml, which documents every
# key) with the stand-up's average CoM height for b = sqrt(dz/g).
base: estimator.yaml

dcm:
  com_height: 0.87  # dz [m]: the average CoM height of the stand-up (paper §II-D): (0.79 start + 0.95 standing) / 2
