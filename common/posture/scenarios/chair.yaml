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
# The arms: ELBOWS OUT (elbow beside the shoulder, ~0.3 m outboard of the hand), not back.
# The elbow angle is fixed by the shoulder-hand distance (about 125 deg here), but the swivel of the arm
# about the shoulder-hand line is free, and it decides how much the armrests can push. With the CoM
# 0.2 m behind the feet a ground force with no moment about the CoM always points backward (-fx >=
# 0.13 fz even with the CoP on the heel edge), so the forward push of the stand-up must come from the
# hands (friction on the armrests, plus normal force that unloads the feet), within the arm torques.
# Measured with the chair wbc QP (services/wbc/config/chair.yaml) at the start posture, x impedance
# masked, x_dd_cmd as given:
#   elbows back (former nominal shoulder pitch -30, roll 35, elbow 80 -> elbow at x = -0.45 behind the
#     hand, forearm lever 0.25 m): the elbows sit on eq. (22) (30 N m) already at rest with ~120 N per hand;
#     the achieved CoM force is 26 N of the 100 N asked (ax 1.26 m/s^2), 67 N of 396 N; in the
#     simulation the planner saturated x_dd_ref at 100 N, the push reached ~20 N, push_timeout, fell back;
#   elbows out (this nominal): 198 of 198 N at 2.5 m/s^2, 245 of 277 N at 3.5, 261 N at 5 (then the
#     shoulder roll/yaw are on eq. (22)); the hands then carry ~380 N each (feet at their 10 N minimum).
# The shoulder yaw is held near -80 deg by its weight: without it the solution sits on its bound
# (-104.7 deg, 0.3 deg from the -105 deg stop; -99 deg with solver.limit_margin 0.1), and the push turns
# the yaw another 5 deg toward the stop. With it: -82.9 deg at rest, -88.6 deg at most in the stand-up.
# The thighs end lower than with the former arms (pelvis 4 cm further back for the same CoM): the
# simulator's seat moved back with them (sim_bridge/config/scenarios/chair.yaml).
nominal:                            # seated: hips and knees near 90 deg, trunk leaning forward
  base_rpy_deg: [0.0, 20.0, 0.0]    # [deg] pelvis pitched forward
  base_orientation_weight: 1.0      # [-]
  symmetric_joints_deg:             # [deg]
    hip_pitch: -80.0
    knee: 90.0
    ankle_pitch: -5.0
    shoulder_pitch: 30.0            # with roll and yaw: upper arms out to the side, elbows outward
    shoulder_roll: 90.0
    shoulder_yaw: -80.0
    elbow: 80.0                     # (the hand targets bend it to ~125 deg)
  weights:                          # [-]
    waist_yaw: 10.0
  symmetric_weights:                # [-]
    shoulder_yaw: 5.0               # keeps the yaw ~23 deg inside its -105 deg stop (see above)
