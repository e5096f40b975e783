# dcm_planner configuration of the scenario "wall" (every key is required unless marked optional;
# unknown keys are errors). Leaning on a wall with both hands (paper §IV-B1). chair.yaml and
# hardware_like.yaml start from this file (`base: wall.yaml`) and change only what differs.
version: 1
scenario: wall

# Active contact set of HOLD and PUSH (names: r_sole, l_sole, r_hand, l_hand); the hands leave it at
# the detach.
contacts: [r_sole, l_sole, r_hand, l_hand]

# HOLD once the estimate is valid: the start posture (CoM, waist, joints) held until the stand-up starts.
stand:
  mode: hold

# The stand-up (Zambella et al., RA-L 2023, §III; see toro/dcm_planner/planner.hpp). Optional section:
# without it the scenario only holds.
standup:
  start_time: 0.1            # [s] sim time of the automatic start (paper: 0.1 s); -1: only on request
                             #     (toro_topic request start_standup)
  mass: 79.2                 # [kg] robot mass m in w_c^z = m (z_dd + g) of eq. (20)
  push:                      # §III-A
    acceleration: 5.0        # K [m/s^2] of eq. (25) (paper: 5)
    ramp_time: 0.05          # K_t [s] of eq. (25) (paper: 0.05)
    saturation_tolerance: 0.5  # [m/s^2] achieved |x_dd| this far below |x_dd_ref| counts as saturated
    saturation_ticks: 10     # [-] consecutive saturated ticks before x_dd_ref is held
    max_duration: 1.0        # [s] the push ends here at the latest (switch cause push_timeout)
  switch:                    # §III-B
    mode: dcm                # dcm: condition eq. (17); fixed_time: at the command + fixed_time (baseline)
    horizon: 0.05           # T_bar [s] of alpha and eq. (16) (the paper has none): 0.05 s puts the wall switch
                             #   at 0.32 s as in the paper; 0.1 s switched at 0.29 s and stood up from 2 of 5
                             #   start offsets (-6..+6 cm), 0.05 s from 3 of 5; with 0.5 s alpha = 0.52 and
                             #   eq. (17) held 40 ms after the command, as soon as the push moved the VRP out
    fixed_time: 0.22         # [s] after the command (fixed_time mode; the paper's switch - 0.1 s)
  detach:                    # hand release: at the switch, or earlier at the arm singularity
    elbow_threshold_deg: 40.0  # [deg] an elbow below this releases both hands (paper §IV-B1)
    arm_posture_deg: [0.0, 10.0, 0.0, 20.0, 0.0, 0.0]  # [deg] both arms after the release: shoulder
                             #     pitch, roll, yaw, elbow, wrist yaw, wrist roll (mirror-consistent URDF)
    arm_time: 1.0            # [s] from the posture at the release to arm_posture
  rise:                      # §III-C
    duration: 0.8            # [s] quintic blend of the CoM references from the switch state to (0, 0, z_f)
    min_height: 0.85         # [m] z_f of eq. (18) is clamped to [min_height, max_height]
    max_height: 0.96         #     (the standing CoM with 30 deg knees is 0.977 m: below it the knees stay bent)
    upright_time: 0.8        # [s] waist reference from the start lean to upright, from the command
  cam:                       # §III-D, eq. (20)-(21)
    x_cor: 0.095             # [m] half our sole length (0.19 m; paper 0.08 for TORO's feet)
    x_off: 0.02              # [m] (paper)
    x_th: 0.05               # [m] (paper)
    kd: 20.0                 # K_d^l [1/s] (paper)
    kp: 100.0                # K_p^l [1/s^2] (paper)
  standing:                  # STANDING once the rise has settled: the rise blend over, |DCM x| < cam.x_th, and
    xy_tolerance: 0.05       # [m] CoM within this of the middle of the feet
    max_speed: 0.1           # [m/s] horizontal CoM speed
