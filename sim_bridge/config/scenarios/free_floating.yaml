# free_floating.yaml: the standing posture with no ground (tests: momentum conservation, pushes; use a
# physics config with gravity [0, 0, 0]).
name: free_floating
urdf: ../../../common/robot/toro.urdf
posture: stand
scene:
  ground: {enabled: false}
