# chair.yaml: sitting on a chair, hands on its armrests (Zambella et al. 2023, Sec. V-A2, Fig. 10(a)).
# Frame {I}: origin in the middle of the feet (between the two sole centres), z up, x forward
# (away from the chair back).
# Units: positions [m], angles [deg] (keys ending in _deg), weights [-].
name: chair
feet:
  - frame: r_sole
    position: [0.0, -0.11295, 0.0]  # [m]
  - frame: l_sole
    position: [0.0, 0.11295, 0.0]   # [m]
com:
  position: [-0.2, 0.0, 0.86]       # [m] x_c0 of the paper
hands:                              # point contacts on the armrests: sphere centres
  - frame: r_hand_contact
    position: [-0.2, -0.35, 0.84]   # [m] x_rh0 of the paper
  - frame: l_hand_contact
    position: [-0.2, 0.35, 0.84]    # [m] x_lh0 of the paper
nominal:                            # seated: hips and knees near 90 deg, trunk leaning forward
  base_rpy_deg: [0.0, 20.0, 0.0]    # [deg] pelvis pitched forward
  base_orientation_weight: 1.0      # [-]
  symmetric_joints_deg:             # [deg]
    hip_pitch: -80.0
    knee: 90.0
    ankle_pitch: -5.0
    shoulder_pitch: -30.0           # upper arms down and back, toward the armrests
    shoulder_roll: 35.0             # elbows outward
    elbow: 80.0
  weights:                          # [-]
    waist_yaw: 10.0
