# hardware_like.yaml: the paper's experiment (Sec. V-B): x_c0 = [0.18, 0, 0.9], hands at x = 0.65,
# y = -/+0.31 (z = 1.0 chosen by common/posture), pushing on a wall: the wall scene (wall.yaml) with the
# hardware posture; the wall face ends at x = 0.69.
base: wall.yaml
name: hardware_like
posture: ../../../common/posture/scenarios/hardware_like.yaml
