# CAN FD bus plan of the TORO-like humanoid: 27 CiA 402 torque drives, pelvis IMU, 4 F/T sensors.
# One bus per limb group. Torque limits are the joint efforts of shared/robot/toro_reference_data.md;
# rated torque (1000 per mille of 0x6071/0x6077) is half the limit unless given.
# Load at 1 kHz with worst-case bit stuffing (see README.md, `canopen_bench`): every bus < 70 %.
# At a 5 Mbit/s data phase the 6-drive buses would be at ~72 % (refused), hence 8 Mbit/s.
rate_hz: 1000
load_limit: 0.70
transport: userspace        # socketcan on the robot; userspace (toro_can hub) on machines without CAN
userspace_quantum_us: 0     # user-space hubs: deliver frames in batches at most this often [us] (fewer
                            # wake-ups, up to that much later than the bus time); 0 = exact; socketcan: unused
run_dir: ""                 # user-space hub sockets: "" = abstract namespace @toro_can/<interface>
master_node_id: 127
timing:
  drive_heartbeat_ms: 100         # 0x1017 of every device
  master_heartbeat_ms: 100        # the master's own heartbeat (node 127)
  drive_consumer_timeout_ms: 300  # 0x1016: a drive faults when the master is silent this long
  heartbeat_timeout_ms: 300       # master: device heartbeat older than this = heartbeat loss
  pdo_timeout_ms: 5               # master: TPDO older than this (5 cycles) = PDO timeout
  sdo_timeout_ms: 50
  sdo_retries: 3                  # start-up SDO transfers re-sent after a timeout (then: error naming the node)
  enable_timeout_ms: 500
  feedback_wait_us: 800           # hw_bridge: wait this long after the cycle start for the answers to SYNC (the
                                  # rest of the period publishes and records; a later answer: next cycle)
safe_state: damping               # damping (-kd * dq within limits) or quick_stop
drive_defaults:
  counts_per_rev: 524288          # 19-bit absolute encoder on the joint output
  zero_counts: 0
  sign: 1
  damping_nms_per_rad: 5.0
buses:
  - name: right_leg
    interface: can0
    nominal_bitrate: 1000000
    data_bitrate: 8000000
    drives:
      - {joint: r_hip_roll,    node_id: 1, torque_limit_nm: 176, damping_nms_per_rad: 10}
      - {joint: r_hip_pitch,   node_id: 2, torque_limit_nm: 100, damping_nms_per_rad: 10}
      - {joint: r_hip_yaw,     node_id: 3, torque_limit_nm: 100, damping_nms_per_rad: 10}
      - {joint: r_knee,        node_id: 4, torque_limit_nm: 165, damping_nms_per_rad: 10}
      - {joint: r_ankle_roll,  node_id: 5, torque_limit_nm: 50}
      - {joint: r_ankle_pitch, node_id: 6, torque_limit_nm: 165}
  - name: left_leg
    interface: can1
    nominal_bitrate: 1000000
    data_bitrate: 8000000
    drives:
      - {joint: l_hip_roll,    node_id: 1, torque_limit_nm: 176, damping_nms_per_rad: 10}
      - {joint: l_hip_pitch,   node_id: 2, torque_limit_nm: 100, damping_nms_per_rad: 10}
      - {joint: l_hip_yaw,     node_id: 3, torque_limit_nm: 100, damping_nms_per_rad: 10}
      - {joint: l_knee,        node_id: 4, torque_limit_nm: 165, damping_nms_per_rad: 10}
      - {joint: l_ankle_roll,  node_id: 5, torque_limit_nm: 50}
      - {joint: l_ankle_pitch, node_id: 6, torque_limit_nm: 165}
  - name: torso
    interface: can2
    nominal_bitrate: 1000000
    data_bitrate: 8000000
    drives:
      - {joint: waist_yaw,  node_id: 1, torque_limit_nm: 100, damping_nms_per_rad: 10}
      - {joint: neck_yaw,   node_id: 2, torque_limit_nm: 8.4, damping_nms_per_rad: 0.5}
      - {joint: neck_pitch, node_id: 3, torque_limit_nm: 8.4, damping_nms_per_rad: 0.5}
    sensors:
      - {name: pelvis_imu, type: imu, node_id: 40}
      - {name: r_foot_ft,  type: ft,  node_id: 41}
      - {name: l_foot_ft,  type: ft,  node_id: 42}
  - name: right_arm
    interface: can3
    nominal_bitrate: 1000000
    data_bitrate: 8000000
    drives:
      - {joint: r_shoulder_pitch, node_id: 1, torque_limit_nm: 100}
      - {joint: r_shoulder_roll,  node_id: 2, torque_limit_nm: 100}
      - {joint: r_shoulder_yaw,   node_id: 3, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: r_elbow,          node_id: 4, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: r_wrist_yaw,      node_id: 5, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: r_wrist_roll,     node_id: 6, torque_limit_nm: 35, damping_nms_per_rad: 2}
    sensors:
      - {name: r_hand_ft, type: ft, node_id: 41}
  - name: left_arm
    interface: can4
    nominal_bitrate: 1000000
    data_bitrate: 8000000
    drives:
      - {joint: l_shoulder_pitch, node_id: 1, torque_limit_nm: 100}
      - {joint: l_shoulder_roll,  node_id: 2, torque_limit_nm: 100}
      - {joint: l_shoulder_yaw,   node_id: 3, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: l_elbow,          node_id: 4, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: l_wrist_yaw,      node_id: 5, torque_limit_nm: 40, damping_nms_per_rad: 2}
      - {joint: l_wrist_roll,     node_id: 6, torque_limit_nm: 40, damping_nms_per_rad: 2}
    sensors:
      - {name: l_hand_ft, type: ft, node_id: 41}
