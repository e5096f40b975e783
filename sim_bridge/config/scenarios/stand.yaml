# stand.yaml: nominal standing on flat ground (schema: sim_bridge/config/README.md).
name: stand
urdf: ../../../common/robot/toro.urdf              # relative to this file
posture: ../../../common/posture/scenarios/stand.yaml
scene:
  ground: {friction: 0.9}
  spawn_gap: 0.0002                                # [m] soles this far above z = 0 at spawn
