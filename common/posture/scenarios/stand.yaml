# stand.yaml: the nominal standing posture (same problem as toro::posture::standingScenario()).
# Frame {I}: origin in the middle of the feet (between the two sole centres), z up, x forward.
# Units: positions [m], angles [deg] (keys ending in _deg), weights [-].
name: stand
feet:                               # sole frames: centre of the sole's bottom face, flat on z = 0
  - frame: r_sole
    position: [0.0, -0.11295, 0.0]  # [m]
    yaw_deg: 0.0                    # [deg] heading about z
  - frame: l_sole
    position: [0.0, 0.11295, 0.0]   # [m]
    yaw_deg: 0.0                    # [deg]
com:
  position: [0.0, 0.0, 0.0]         # [m] above the middle of the feet; z is not a task here
  axes: [x, y]                      # the CoM height follows from the posture
nominal:                            # posture regularisation target; unlisted joints: 0 deg, weight 1
  base_rpy_deg: [0.0, 0.0, 0.0]     # [deg] pelvis roll, pitch, yaw (upright)
  base_orientation_weight: 1.0      # [-]
  symmetric_joints_deg:             # [deg] applied to r_<name> and l_<name> (mirror-consistent URDF)
    hip_pitch: -15.0                # flexion is negative
    knee: 30.0                      # slightly bent knees (hip + knee + ankle pitch = 0: feet flat)
    ankle_pitch: -15.0              # dorsiflexion is negative
    shoulder_roll: 8.0              # arms slightly abducted, clear of the thighs
    elbow: 20.0
