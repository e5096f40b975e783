# wall.yaml: leaning on a wall with both hands (paper Sec. V-A1): x_c0 = [0.251, 0, 0.79], hands
# [0.9, -/+0.3, 1.0] (the posture file holds the targets).
name: wall
urdf: ../../../common/robot/toro.urdf
posture: ../../../common/posture/scenarios/wall.yaml
scene:
  ground: {friction: 0.9}
  wall:
    distance: hands            # face at the solved hand-sphere surfaces (x = 0.94); or a number [m]
    friction: 0.8
    size: [0.2, 3.0, 2.5]      # [m] thickness, width, height
  spawn_gap: 0.0002
