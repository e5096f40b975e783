# state_estimator configuration of the scenario "chair": the default (estimator.yaml, which documents every
# key) with the stand-up's average CoM height. Seated, the feet carry only a few newtons until the
# controller loads them: lower sole contact thresholds than the default.
base: estimator.yaml

contacts:
  r_sole: {on_force: 5.0, off_force: 2.0}     # [N] seated: the feet carry little until the robot pushes
  l_sole: {on_force: 5.0, off_force: 2.0}     # [N]

dcm:
  com_height: 0.905  # dz [m]: the average CoM height of the stand-up (paper §II-D): (0.86 start + 0.95 standing) / 2
