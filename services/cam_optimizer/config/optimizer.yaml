# cam_optimizer configuration: whole-body motion optimizer of the CAM (Zambella et al., RA-L 2023,
# §II-C, eq. (8)-(10), eq. (19); see toro/cam_optimizer/optimizer.hpp). Every key is required; unknown
# keys are errors. The node reads config/<scenario>.yaml when there is one (wall.yaml: `base: optimizer.yaml`
# and what differs), else this file.
version: 1

# false: the node passes the planner's references through (MOTION_PASSTHROUGH) in every phase.
enabled: true

# K_p of eq. (10), x_a^d velocity = x_a^ref velocity + K_p (x_a^ref - x_a^opt). Tuned on the wall stand-up:
# a stiff waist and loose arms (weights below) let the arms absorb the CAM while the waist comes back
# toward upright in the rise; with waist 5 / arms 5 / weight 1 the pelvis stayed pitched ~50 deg through the
# rise, the hip pitch joints sat on their eq. (22) limit and the soles slid 16 mm (with eq. (9) an equality;
# wall.yaml weighs it instead, which brings the pelvis upright in the rise).
kp:
  waist: 10.0               # [1/s] waist orientation error (rotation vector of R_ref R_opt^T, world)
  arms: 1.0                 # [1/s] arm joint position errors (double support only)

# QP cost: 1/2 sum w_i (x_a,i - x_a,i^d)^2 + 1/2 rate ||x_a - x_a^prev||^2 (velocities).
weights:
  waist: 10.0               # w of the 3 waist angular velocity components
  arms: 1.0                 # w of the 12 arm joint velocities
  rate: 10.0                # w_rate; bounds the change of x_a per tick, e.g. at the hand-over
  cam_double_support: 0.0   # w_l [(kg m^2/s)^-2] of eq. (9) in double support: 0 = a hard equality (the
                            #   paper); > 0 = the cost term 1/2 w_l |A_a x_a - b|^2 (see wall.yaml)

# Box bounds on the adjusted velocities.
limits:
  waist_angular_velocity: 2.0   # [rad/s] per world axis
  arm_velocity_fraction: 0.5    # [-] of each arm joint's URDF velocity limit (0, 1]

# Integration of the optimised waist orientation and arm joint positions: the time step is the
# difference of the header times, clamped to [min, max].
dt:
  min: 0.0001               # [s]
  max: 0.02                 # [s]

# epsilon of the pseudo-inverse of J in eq. (8): A-bar^T = (J J^T + epsilon I)^-1 J A^T.
jacobian_regularization: 1.0e-12

# Active-set changes per QP solve (the QP has 3 or 15 variables).
qp_max_iterations: 50

# STANDING (the rise is over: the DCM at rest over the feet): the dynamic part of the stand-up is done and
# the optimised waist orientation / arm command is handed back to the planner's references (upright
# waist, arm posture) along a quintic time scaling in this time (MOTION_PASSTHROUGH). With eq. (9) a hard
# equality and l_c^ref = 0 the waist could only come upright by swinging the arms about twice its angle
# (CAM per rad/s: pelvis pitch 5.4, shoulder pitch 0.8 kg m^2/s): without the hand-back the robot ends
# the stand-up with the pelvis pitched ~30 deg (see services/cam_optimizer/README.md).
standing_hand_back_time: 0.8   # [s] > 0
