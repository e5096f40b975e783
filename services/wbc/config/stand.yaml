# wbc configuration: standing in double support (the reference schema; every key is required unless
# marked optional). Passivity-based whole-body controller, Zambella et al. RA-L 2023 §II-B, §IV-A.
# Frames: world {I} (origin between the feet, z up, x toward the wall / chair direction).
control_period: 0.001             # [s] control tick; the contact ramps advance by this per step
torque_limit_fraction: 0.75       # [-] eq. (22): tau_max = 0.75 * URDF effort (paper §IV-A)

com_impedance:                    # eq. (5) linear part, world axes x, y, z
  stiffness: [1500.0, 1500.0, 1500.0]   # K_c [N/m]
  damping: [400.0, 400.0, 400.0]        # D_c [N s/m] (about 0.6 of critical for 79.2 kg)
waist_impedance:                  # eq. (5) angular part on the base (pelvis) orientation, world axes
  stiffness: [500.0, 500.0, 500.0]      # rotational spring [N m/rad]
  damping: [50.0, 50.0, 50.0]           # B_b [N m s/rad]

feedforward: full                 # full: w_ff = M_c nu_dot_cmd + C_c nu_cmd eq. (6), tau_ff eq. (7); linear: m*xdd_cmd only

qp:                               # wrench distribution QP eq. (6)
  wrench_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # [-] on (force [N]; torque [N m]) errors. Equal: when a
      # push drives the CoP to a sole's edge the QP gives up some of the waist's moment (the upper body
      # pitches: a hip strategy) for CoM force. With the angular part 10x (kept by wall.yaml, chair.yaml,
      # hardware_like.yaml) the 200 N push (BalancePush x200) stood on the ankles alone: CoM 66.7 mm
      # forward of 85 mm of usable sole, and it fell with 40, 60 or 100 Bullet solver iterations instead of
      # 50. Equal: 52.7 mm, and it stands with 30, 40, 50 and 60 (not 100: test/bench/PROFILE.md).
  regularization: 1.0e-4          # epsilon of epsilon*|w|^2 [-]
  even_split_weight: 0.0          # optional, [-] weight of (f_n right sole - f_n left sole)^2
  squeeze_weight: 0.1             # optional, [-] weight of ((f_r_sole - f_l_sole).d)^2, d the horizontal unit
      # vector from the right sole to the left: their internal force, which changes no CoM wrench. Why:
      # without it, while the hip pitch joints sit on their eq. (22) limit in a stand-up's rise, the QP
      # squeezed or spread the soles with +-150-290 N (|f_t|/f_z at the pyramid's 0.49) to shift load off
      # them; realised forces off the commanded ones then slid a sole (hardware_like, start 0.75 s:
      # 10.9 mm). 0.1: 100 N on each sole (a difference of 200 N) costs what 63 N of CoM force error does.
      # wall.yaml sets 0 (see there).
  max_iterations: 200             # active-set changes per solve
  max_fallback_ticks: 10          # ticks on the last good solution before the controller fails

contacts:
  ramp_time: 0.1                  # [s] force bounds ramp between 0 and full over this time
  feet:                           # surface contacts (r_sole, l_sole)
    friction: 0.7                 # mu [-] (inscribed pyramid mu/sqrt(2) in the QP); ground is 0.9 in sim
    min_normal_force: 10.0        # [N] f_z >= this when the contact is fully active
    max_normal_force: 2000.0      # [N]
    sole_length: 0.19             # [m] along the sole x axis, frame centred
    sole_width: 0.10              # [m] along the sole y axis
    cop_margin: 0.01              # [m] CoP kept this far inside every edge
    yaw_torque_coefficient: 0.02  # [m] |tau_z| <= this * f_z
  r_hand:                         # point contact at r_hand_contact (sphere centre)
    friction: 0.6                 # mu [-]
    min_normal_force: 0.0         # [N]
    max_normal_force: 1000.0      # [N] f_perp limit (paper: 1000 N sim, 50 N hardware)
    normal: [-1.0, 0.0, 0.0]      # world direction in which the environment pushes the hand (wall ahead)
  l_hand:
    friction: 0.6
    min_normal_force: 0.0
    max_normal_force: 1000.0
    normal: [-1.0, 0.0, 0.0]

joint_impedance:                  # tau_f^imp = K_q (q - q_cmd) + D_q (qd - qd_cmd), free joints only
  stiffness: 50.0                 # [N m/rad] default
  damping: 3.0                    # [N m s/rad] default
  joints:                         # optional per-joint overrides
    waist_yaw: {stiffness: 200.0, damping: 10.0}
    neck_yaw: {stiffness: 10.0, damping: 0.5}
    neck_pitch: {stiffness: 10.0, damping: 0.5}
    r_wrist_yaw: {stiffness: 20.0, damping: 1.0}
    r_wrist_roll: {stiffness: 20.0, damping: 1.0}
    l_wrist_yaw: {stiffness: 20.0, damping: 1.0}
    l_wrist_roll: {stiffness: 20.0, damping: 1.0}

safe_damping:                     # JointCommand.damping: gains the bridge applies in safe mode
  default: 5.0                    # [N m s/rad]
  joints:                         # optional overrides [N m s/rad]
    neck_yaw: 1.0
    neck_pitch: 1.0

# wall.yaml, chair.yaml and hardware_like.yaml start from this file (`base: stand.yaml`) and change only
# what differs.
