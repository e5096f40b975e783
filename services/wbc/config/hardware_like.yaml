# wbc configuration: hardware-like wall scenario (paper §V-C): hands at x = 0.65 m on a wall ahead,
# f_perp <= 50 N as on the real robot (paper §IV-A). The standing configuration (stand.yaml, which
# documents every key) with the real robot's hand force limit.
base: stand.yaml

contacts:
  r_hand:
    max_normal_force: 50.0        # [N] f_perp limit of the real robot (paper §IV-A)
  l_hand:
    max_normal_force: 50.0        # [N] f_perp limit of the real robot (paper §IV-A)

qp:
  wrench_weights: [1.0, 1.0, 0.5, 10.0, 10.0, 10.0]   # the wall's (wall.yaml, and why there): with stand.yaml's
      # f_z weight 1 and the CAM QP's weighted eq. (9) (cam_optimizer/config/hardware_like.yaml) 3 of 18 start
      # times slid 10.9-48.7 mm (test/campaigns/standup_start_sweep.sh, TORO_SWEEP_SCENARIO=hardware_like:
      # 0.75, 0.9, 1.2 s with the equality); with both 1 of 18 (0.75 s: 10.9 mm), slip 5.1-7.9 mm otherwise,
      # upright and still 1.61-1.67 s after the command (1.83-1.84 s before).
