# The robot's bus plan (toro_buses.yaml) with the supervision times relaxed for the drive emulator on a
# shared 2-core machine that also runs the whole control stack without real-time scheduling: there a
# process can stall for tens to hundreds of milliseconds, which on the robot would be a fault. The
# buses, drives, sensors, frames and loads are the robot's; only the timeouts and the cycle differ.
# Used by `TORO_DEMO_BRIDGE=can deploy/run_demo.sh` and the BalanceCan test; never on the robot
# (hw_bridge refuses the stretched cycle on socketcan).
base: toro_buses.yaml
timing:
  pdo_timeout_ms: 1000
  drive_consumer_timeout_ms: 2000
  heartbeat_timeout_ms: 2000
  enable_timeout_ms: 3000
  sdo_timeout_ms: 1000
  # The cycle waits for the answers to its SYNC (up to 3 ms) before the next SYNC: on a machine that
  # cannot run the emulator, the buses and the control stack in real time the cycle stretches (the
  # simulation is SYNC-driven, so it slows down with it) instead of publishing states that mix two
  # cycles. Never on the robot: drives in cyclic synchronous mode expect a fixed SYNC period.
  feedback_wait_us: 3000
