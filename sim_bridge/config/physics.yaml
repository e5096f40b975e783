# physics.yaml: Bullet parameters of the toro_sim_world plant (schema: sim_bridge/config/README.md).
# Units: SI. Every key is optional; the values below are the defaults of toro::sim::PhysicsConfig.
control_period: 0.001          # [s] one Plant::step() = one 1 kHz control tick
substeps: 2                    # physics steps per control tick (0.5 ms each)
gravity: [0.0, 0.0, -9.81]     # [m/s^2]
solver:
  iterations: 50               # at most this many PGS iterations of btMultiBodyConstraintSolver per physics step,
  residual_threshold: 0.0      # [m^2/s^2] fewer once an iteration's residual is this small (0: all iterations;
                               #   1e-10 with 100 iterations: bridge step -20 %, but see test/bench/PROFILE.md)
  contact_erp: 0.2             # [-] fraction of the contact penetration removed per physics step
  contact_cfm: 0.0             # [-]
  friction_erp: 0.2            # [-]
  joint_limit_erp: 0.2         # [-]
  linear_slop: 0.0             # [m]
  max_constraint_impulse: 1.0e4  # [N s] per joint-limit constraint (Bullet's default 100 is too low)
  cone_friction: false         # false: friction pyramid (SOLVER_DISABLE_IMPLICIT_CONE_FRICTION)
  articulated_warmstart: true
contact:
  restitution: 0.0             # [-]
  force_threshold: 1.0         # [N] a contact flag is set above this normal force
  collision_margin: 0.001      # [m] margin of the box and cylinder shapes
self_collision:
  enabled: true
  # Each collider is always excluded with its nearest collider-carrying ancestor (pelvis-thigh through
  # the hip links, thigh-shank, shank-foot, torso-upper arm, ...); the pairs below, the neighbours
  # common/robot/README.md names, are therefore already covered and listed to be explicit. Add pairs here.
  exclude:
    - [pelvis, r_thigh]
    - [pelvis, l_thigh]
    - [r_thigh, r_shank]
    - [l_thigh, l_shank]
joint_friction:
  default: {viscous: 0.1, coulomb: 0.2}   # [N m s/rad], [N m]
  coulomb_velocity: 0.01       # [rad/s] tanh smoothing of the Coulomb term
  joints: {}                   # per joint, e.g. r_knee: {viscous: 0.5, coulomb: 1.0}
sensors:
  seed: 1
  joint_position_noise: 0.0    # [rad] white, std dev
  joint_velocity_noise: 0.0    # [rad/s]
  joint_torque_noise: 0.0      # [N m]
  wrench_force_noise: 0.0      # [N]
  wrench_torque_noise: 0.0     # [N m]
  imu:
    gyro_noise: 0.0            # [rad/s]
    gyro_bias: [0.0, 0.0, 0.0] # [rad/s] IMU axes
    accel_noise: 0.0           # [m/s^2]
    accel_bias: [0.0, 0.0, 0.0]
    orientation_noise: 0.0     # [rad] small-angle, per axis
