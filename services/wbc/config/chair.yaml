# wbc configuration: chair standing-up (paper §V-B): hands on the armrests, which push the hands up
# (+z); f_perp <= 1000 N (simulation). The standing configuration (stand.yaml, which documents every
# key) with the hands' contact normals up.
# qp.wrench_weights: the angular part 10x (stand.yaml's until 2026-12-18, which is now 1x for push
# recovery), measured when the chair's push failed (~20 N of 100 N): the push was limited by the arm
# posture (elbows on eq. (22) at rest, see common/posture/scenarios/chair.yaml), not by this weight. With
# 1x at the old posture the QP reached 65 of 100 N only by leaving a -42 N m pitch-back moment error
# (243 N with -187 N m at 5 m/s^2), i.e. it buys x force with a backward fall.
base: stand.yaml

qp:
  wrench_weights: [1.0, 1.0, 1.0, 10.0, 10.0, 10.0]

contacts:
  r_hand:
    normal: [0.0, 0.0, 1.0]       # armrest below the hand pushes it up
  l_hand:
    normal: [0.0, 0.0, 1.0]       # armrest below the hand pushes it up
