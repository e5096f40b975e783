# hardware_like.yaml: the paper's experiment (Sec. V-B): x_c0 = [0.18, 0, 0.9], hands at x = 0.65,
# y = -/+0.31 (z = 1.0 chosen by common/posture), pushing on a wall.
name: hardware_like
urdf: ../../../common/robot/toro.urdf
posture: ../../../common/posture/scenarios/hardware_like.yaml
scene:
  ground: {friction: 0.9}
  wall:
    distance: hands            # x = 0.69
    friction: 0.8
    size: [0.2, 3.0, 2.5]
  spawn_gap: 0.0002
