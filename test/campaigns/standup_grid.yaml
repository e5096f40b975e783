# Default stand-up campaign grid (test/campaigns/README.md): the wall stand-up from start postures whose CoM
# x target is shifted by -5 .. +6 cm, with the 3D-DCM switch and with the fixed-time baseline: 10 runs of
# 6 s in lockstep. -5 cm is the furthest back the IK reaches as a lean (at -6 cm its solution breaks the
# mirror symmetry on a joint limit and sim_bridge refuses it: posture::mirrorAsymmetry).
ticks: 6000
axes:
  scenario: [wall]
  start_com_dx: [-0.05, -0.03, 0, 0.03, 0.06]   # [m]
  switch_mode: [dcm, fixed_time]
