# cam_optimizer configuration of the hardware-like wall stand-up (50 N hands): the wall's, eq. (9) weighted in
# the rise (see wall.yaml). With the wbc's f_z weight 0.5 (wbc/config/hardware_like.yaml) 17 of 18 start
# times pass (test/campaigns/standup_start_sweep.sh with TORO_SWEEP_SCENARIO=hardware_like; the start at
# 0.75 s slides 10.9 mm), against 15 of 18 with the equality and stand.yaml's weights (0.75, 0.9, 1.2 s:
# 25.9, 33.6, 48.7 mm).
base: wall.yaml
