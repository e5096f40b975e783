# chair.yaml: sitting on a chair, hands on the armrests (paper Sec. V-A2): x_c0 = [-0.2, 0, 0.86],
# hands [-0.2, -/+0.35, 0.84].
name: chair
urdf: ../../../common/robot/toro.urdf
posture: ../../../common/posture/scenarios/chair.yaml
scene:
  ground: {friction: 0.9}
  chair:
    friction: 0.8
    seat:
      # [m] top, or "contact" (raised until it touches the thighs/pelvis: 0.5566 for the shipped posture).
      # 4.6 mm below the thighs: the robot starts on its feet and hands, the controller's contacts (the
      # seat is not one), as at the start of the paper's push phase; the seat catches it if it sags.
      height: 0.552
      # The seat is 0.034 m further back than first shipped (centre -0.42, front edge -0.195): the
      # elbows-out arm posture (common/posture/scenarios/chair.yaml) moves the arms' mass forward, so the
      # IK puts the pelvis 4 cm further back and the thighs lower; at the old edge the thighs would be
      # 10 mm inside this seat height ("contact" there: 0.5419; sim_bridge refuses such a spawn).
      # With this edge the seat at "contact" is again at 0.5566 (measured), so 0.552 is again 4.6 mm
      # below the thighs.
      center_xy: [-0.454, 0.0] # [m]
      size: [0.45, 0.50, 0.05] # [m] front edge at x = -0.229
    armrests:
      height: hands            # tops at the solved hand-sphere bottoms (z = 0.80); or a number [m]
      size: [0.30, 0.08, 0.04] # [m] centred under each hand
  spawn_gap: 0.0             # feet touching exactly
