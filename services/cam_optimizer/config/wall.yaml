# cam_optimizer configuration of the wall stand-up: optimizer.yaml (which documents every key) with
# eq. (9) weighted in double support (the rise) instead of a hard equality; the push phase (hands held)
# keeps it an equality, eq. (19). Why (toro/cam_optimizer/optimizer.hpp, "eq. (9) weighted"): as an
# equality with l_c^ref ~ 0 the waist can only turn by swinging the arms the other way, so the pelvis
# stayed pitched ~50 deg through the rise, the hip pitch joints sat on their eq. (22) limit and the soles
# slid 6.5-7.4 mm (24 start times, test/campaigns/standup_start_sweep.sh). Weighted at 0.3 the pelvis is
# upright by the end of the rise (as in the paper's Fig. 9), at the price of up to ~12 kg m^2/s of CAM the
# wbc absorbs: 24 of 24 start times pass, slip 2.5-3.1 mm, upright and still 1.43 s after the command
# (1.60-1.63 before). Measured: 0.05 3.9 mm and 1.9 s; 0.1 3.7 mm, 1.41 s; 1.0 a sole lost contact
# (1 of 3 starts); 3.0 6.8-7.1 mm. The chair keeps the equality: weighted (0.03-0.3) its straight arms stay
# on the armrests with ~300 N for 0.3 s after the release (with the equality the arms' CAM swing lifts them).
base: optimizer.yaml

weights:
  cam_double_support: 0.3
  # optimizer.yaml's 10 made the rise's solution jump for a tick where the arm joints leave their velocity
  # bounds (the rise runs them there): the waist command took the CAM (omega_z 0.8 rad/s, omega_y to its
  # bound), the wbc's waist damping turned it into a ~34 N m yaw moment; with the one-tick command delay
  # (lockstep_command_delay 1, as realtime and the robot) a sole's force then dropped to 0 for a tick
  # (starts 1.029 and 1.35 s of 25). 40: 25 of 25, slip 2.7-3.2 mm (test/bench/PROFILE.md).
  rate: 40.0
