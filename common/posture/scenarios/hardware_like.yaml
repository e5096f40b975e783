# hardware_like.yaml: the paper's hardware experiment (Sec. V-B, Fig. 12(a)): hands on a support.
# The paper gives the hands' x and y only (x = 0.65, y = -/+0.31 m); the hand height z = 1.0 m is
# this project's choice (the wall scenario's hand height), stated here and in the README.
# Frame {I}: origin in the middle of the feet (between the two sole centres), z up, x toward the support.
# Units: positions [m], angles [deg] (keys ending in _deg), weights [-].
name: hardware_like
feet:
  - frame: r_sole
    position: [0.0, -0.11295, 0.0]  # [m]
  - frame: l_sole
    position: [0.0, 0.11295, 0.0]   # [m]
com:
  position: [0.18, 0.0, 0.9]        # [m] x_c0 of the paper
hands:                              # point contacts: centre of the hand contact sphere
  - frame: r_hand_contact
    position: [0.65, -0.31, 1.0]    # [m] z chosen (see above)
  - frame: l_hand_contact
    position: [0.65, 0.31, 1.0]     # [m]
nominal:
  base_rpy_deg: [0.0, 30.0, 0.0]    # [deg] pelvis pitched forward (trunk leaning toward the support)
  base_orientation_weight: 3.0      # [-] a forward-leaning trunk rather than saturated ankles
  symmetric_joints_deg:             # [deg]
    hip_pitch: -50.0
    knee: 30.0
    ankle_pitch: -10.0
    shoulder_pitch: 50.0
    shoulder_roll: 10.0
    elbow: 70.0
  weights:                          # [-]
    waist_yaw: 10.0
