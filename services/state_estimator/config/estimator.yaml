# state_estimator configuration (every key is required; unknown keys are errors).
# Read by the state_estimator node (default path; --config FILE overrides it); the scenario files
# (wall.yaml, chair.yaml, hardware_like.yaml) start from it with `base: estimator.yaml`.
version: 1

period: 0.001          # [s] nominal control period; used when two samples' times give no usable step
max_time_step: 0.02    # [s] a time step larger than this (or <= 0) is replaced by `period`

# Contact state from the measured normal force (contact frame z) with hysteresis:
# in contact once the force exceeds on_force, out of contact once it drops below off_force.
contacts:
  r_sole: {on_force: 30.0, off_force: 10.0}   # [N]
  l_sole: {on_force: 30.0, off_force: 10.0}   # [N]
  r_hand: {on_force: 15.0, off_force: 5.0}    # [N]
  l_hand: {on_force: 15.0, off_force: 5.0}    # [N]

# Base position/velocity: complementary filter. Predict with the IMU acceleration R a_imu + g, correct
# toward the leg-kinematics position/velocity of the soles in contact (the sole point under the centre of
# pressure stationary: exact for a flat sole and for a sole rolling about its heel or toe edge).
base_filter:
  position_gain: 20.0          # L_p [1/s], in (0, 0.5/period]
  velocity_gain: 30.0          # L_v [1/s], in (0, 0.5/period]
  use_imu_acceleration: true   # false: predict with zero acceleration (kinematics low-passed only)
  min_foot_weight: 1.0         # [N] a sole in contact weighs at least this much in the average
  align_yaw_to_feet: false     # true: at initialisation turn the world about z so the feet head +x
                               # (hardware, where the IMU yaw is arbitrary); the simulator's world is {I}
  sole_half_length: 0.095      # [m] half the sole length (x): the centre of pressure is clamped to the sole
  sole_half_width: 0.05        # [m] half the sole width (y); toro.urdf sole box 0.19 x 0.10 m

# CoM observer, paper eq. (23)-(24).
com_observer:
  kd: 25.0   # K_d [1/s] eq. (23)
  kp: 10.0   # K_p [1/s] eq. (24)
  # The acceleration of eq. (23): controller = the contact wrenches of the wbc's QP (the paper's, §IV-A;
  # WbcStatus of the command that drove the last step); contact_sensors = the measured contact wrenches
  # (RobotState, rotated to the world by the leg/arm kinematics).
  acceleration: controller

# DCM xi = x_c + b xdot_c, VRP v = x_c - b^2 xddot_c, b = sqrt(dz / g) (paper Sec. II-D).
dcm:
  com_height: 0.0   # dz [m]; 0 = the CoM height above the soles at initialisation
