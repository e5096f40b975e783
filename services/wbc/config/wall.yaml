# wbc configuration: wall-assisted standing-up (paper §V-A): hands on a wall ahead (x = 0.94 m),
# the wall pushes the hands toward -x; f_perp <= 1000 N (simulation). The standing configuration
# (stand.yaml, which documents every key) with a stiffer CoM impedance.
base: stand.yaml

com_impedance:
  stiffness: [2500.0, 2500.0, 2500.0]   # K_c [N/m]
  damping: [600.0, 600.0, 600.0]        # D_c [N s/m] (about 0.7 of critical for 79.2 kg)
                                        # (stand-up: 1500/400 left the CoM drifting 1.7 cm after the waist
                                        # came upright, still only 2.2 s after the command; 2500/600: 1.6 s)

qp:
  squeeze_weight: 0.0   # not stand.yaml's 0.1. Why: the wall's rise passed every start time without it
      # (24/24, slip 2.5-3.1 mm; with it 2.61-3.27 mm, no better), and the start-posture grid
      # (test/campaigns/standup_grid.yaml, eq. (17) switch) got worse with it: the CoM 3 cm forward fell
      # (stayed up without it), 6 cm forward did not settle (stood up without it). The chair and
      # hardware_like keep it (their slips 8.8 -> 5.0 and 10.9 -> 5.3 mm).
  wrench_weights: [1.0, 1.0, 0.5, 10.0, 10.0, 10.0]   # stand.yaml's with half the weight on f_z. Why: in the
      # rise the hip pitch joints sit on their eq. (22) limit for ~0.6 s and the QP cannot meet w_des; with
      # f_z at 1 it bought vertical force with +-150-230 N internal lateral sole forces whose sign depended
      # on the start tick, and when they pushed the feet apart the soles slid 11.5-15 mm (about 1 start tick
      # in 10: 0.434, 2.401, 2.434, 2.851 s). At 0.5 it gives up a little more f_z instead: 24 of 24 start
      # times in 0.3-3.6 s passed (test/campaigns/standup_start_sweep.sh), slip 6.5-7.2 mm, upright and
      # still 1.61-1.63 s after the command (1.59 before). f_z at 3 fell at 5 of 8 starts. (All with the
      # CAM QP's eq. (9) an equality; with it weighted in the rise, cam_optimizer/config/wall.yaml, the hips
      # are on their limit 0.41 s instead of 0.66 s and the soles slide 2.5-3.1 mm.)
