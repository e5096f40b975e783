# wall.yaml: leaning on a wall with both hands (Zambella et al. 2023, Sec. V-A, Fig. 5(a)).
# Frame {I}: origin in the middle of the feet (between the two sole centres), z up, x toward the wall.
# Units: positions [m], angles [deg] (keys ending in _deg), weights [-].
name: wall
feet:                               # sole frames: centre of the sole's bottom face, flat on z = 0
  - frame: r_sole
    position: [0.0, -0.11295, 0.0]  # [m]
  - frame: l_sole
    position: [0.0, 0.11295, 0.0]   # [m]
com:
  position: [0.251, 0.0, 0.79]      # [m] x_c0 of the paper
hands:                              # point contacts: centre of the hand contact sphere (radius 0.04 m)
  - frame: r_hand_contact
    position: [0.9, -0.3, 1.0]      # [m] x_rh0 of the paper
  - frame: l_hand_contact
    position: [0.9, 0.3, 1.0]       # [m] x_lh0 of the paper
nominal:                            # human-like lean: bent hips and knees, arms reaching forward
  base_rpy_deg: [0.0, 25.0, 0.0]    # [deg] pelvis pitched forward (leaning toward the wall)
  base_orientation_weight: 1.0      # [-]
  joints_deg:                       # [deg]
    waist_yaw: 0.0
  symmetric_joints_deg:             # [deg] applied to r_<name> and l_<name>
    hip_pitch: -40.0
    knee: 50.0
    ankle_pitch: -10.0
    shoulder_pitch: 70.0            # arms forward
    shoulder_roll: 10.0
    elbow: 60.0                     # bent, well away from the 40 deg singularity threshold
  weights:                          # [-] keep the waist straight
    waist_yaw: 10.0
solver:
  # The ankles would otherwise end 0.3 deg from their -45 deg dorsiflexion stop: a joint resting on its
  # stop in the simulator passes torque the controller does not command (the feet roll onto the toes).
  limit_margin: 0.1                 # [rad] every joint at least 5.7 deg inside its limits
