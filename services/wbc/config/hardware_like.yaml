# wbc configuration: hardware-like wall scenario (paper §V-C): hands at x = 0.65 m on a wall ahead,
# f_perp <= 50 N as on the real robot (paper §IV-A). The standing configuration (stand.yaml, which
# documents every key) with the real robot's hand force limit.
base: stand.yaml

contacts:
  r_hand:
    max_normal_force: 50.0        # [N] f_perp limit of the real robot (paper §IV-A)
  l_hand:
    max_normal_force: 50.0        # [N] f_perp limit of the real robot (paper §IV-A)
