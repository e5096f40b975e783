# wbc configuration: wall-assisted standing-up (paper §V-A): hands on a wall ahead (x = 0.94 m),
# the wall pushes the hands toward -x; f_perp <= 1000 N (simulation). The standing configuration
# (stand.yaml, which documents every key) with a stiffer CoM impedance.
base: stand.yaml

com_impedance:
  stiffness: [2500.0, 2500.0, 2500.0]   # K_c [N/m]
  damping: [600.0, 600.0, 600.0]        # D_c [N s/m] (about 0.7 of critical for 79.2 kg)
                                        # (stand-up: 1500/400 left the CoM drifting 1.7 cm after the waist
                                        # came upright, still only 2.2 s after the command; 2500/600: 1.6 s)
