# The whole toro-standup system. Schema: deploy/profiles/README.md.
#   toro_launch --profile deploy/profiles/toro.yaml [--bridge sim|can] [--mode lockstep|realtime]
#               [--scenario NAME_OR_FILE] [--ticks N] [--domain D]
# Across two computers (deploy/profiles/README.md "Two hosts"), the robot's and the control PC's:
#   robot:   toro_launch ... --set host=robot --set discovery=server --set discovery_address=ROBOT_ADDR
#   control: toro_launch ... --set host=control --set discovery=server --set discovery_address=ROBOT_ADDR
version: 1
name: toro
description: >
  Simulated (bridge=sim) or CAN (bridge=can, with the drive emulator on this machine) stand-up stack.

variables:
  bridge:
    default: sim
    choices: [sim, can]
    description: sim = Bullet sim_bridge; can = hw_bridge on SocketCAN plus the drive emulator
  controller:
    default: chain
    choices: [chain, pd_hold, none]
    description: chain = the four control services; pd_hold = the PD + gravity TEST FIXTURE alone (bridge
      tests); none = only the bridge (a test or an external tool sends the commands)
  plant:
    default: bullet
    choices: [bullet, placeholder]
    description: sim_bridge only; placeholder = the PLACEHOLDER joint plant (DDS plumbing tests, no Bullet)
  mode:
    default: lockstep
    choices: [lockstep, realtime]
  scenario:
    default: stand
    description: scenario name or scenario file, passed to every process
  ticks:
    default: 0
    type: int
    min: 0
    description: the bridge stops after this many 1 kHz ticks and the run ends; 0 = until signalled
  domain:
    default: 0
    type: int
    min: 0
    max: 232
    env: TORO_DOMAIN_ID
    description: DDS domain (exported to every process as TORO_DOMAIN_ID)

  host:
    default: all
    choices: [all, robot, control]
    env: TORO_HOST
    description: which part of the stack this computer runs; all = everything here; robot = the bridge
      (with bridge=can the drive emulator too) and, with discovery=server, the discovery server; control =
      the controllers (controller=chain or pd_hold). A control host has no main process, it runs until
      signalled
  discovery:
    default: local
    choices: [local, server]
    env: TORO_DISCOVERY
    description: local = one computer (UDP on loopback, unicast initial peers on
      127.0.0.1); server = across computers, every process a client of the Fast DDS Discovery Server at
      discovery_address:discovery_port (run by the robot host), data over UDPv4 only (no shared memory)
  discovery_address:
    default: 127.0.0.1
    env: TORO_DISCOVERY_ADDRESS
    description: discovery=server; the discovery server's IPv4 address (the robot computer's address on
      the robot link), where the robot host's server listens and every process looks for it
  discovery_port:
    default: 11811
    type: int
    min: 1
    max: 65535
    env: TORO_DISCOVERY_PORT
    description: discovery=server; the discovery server's UDP port

  estimator_source:
    default: estimate
    choices: [estimate, truth]
    description: state_estimator; truth = pass the simulator's ground truth through (DIAGNOSIS ONLY, sim)

  realtime_max_lag:
    default: 3
    type: int
    min: 1
    max: 1000
    description: sim_bridge / hw_bridge realtime watchdog [ticks]; the newest valid command lagging more
      trips safe mode

  lockstep_command_delay:
    default: "1"
    choices: ["0", "1"]
    description: sim_bridge and state_estimator, lockstep; ticks from a state to the step its command drives. 1 = the next, as in
      realtime and on the robot (the plant steps while the chain computes); 0 = the same tick (the plant
      waits for the chain, a tick costs both; test/bench/PROFILE.md)

  standup_start:
    default: config
    description: dcm_planner; sim time [s] at which the stand-up starts, -1 = only on an operator request
      (toro_topic request start_standup), config = the scenario file's standup.start_time

  push:
    default: none
    description: sim_bridge only; pushes on the simulation clock, START_S:FX,FY,FZ:DURATION_S[:FRAME] separated
      by ';' (e.g. 1:100,0,0:0.1 = 100 N in +x on the pelvis at t = 1 s for 0.1 s), or none

  planner_config:
    default: ""
    description: dcm_planner; its configuration file (passed as --config), "" = the scenario's
      services/dcm_planner/config/<scenario>.yaml; a relative path is relative to the current directory
      (e.g. a copy with standup.switch.mode fixed_time, as test/campaigns/standup_campaign.sh writes)

  # Campaign knobs on the simulated world (sim_bridge only, Bullet plant; the defaults change nothing;
  # sim_bridge refuses a malformed or out-of-range value at start-up, exit code 2; see
  # sim_bridge/config/README.md "World overrides").
  start_com_dx:
    default: "0"
    description: sim_bridge; [m] in [-0.15, 0.15], added to the scenario's start CoM x target before the
      initial-posture IK (hands and feet stay where the scenario puts them)
  mass_scale:
    default: "1"
    description: sim_bridge; in [0.8, 1.2], every body's mass and inertia in the SIMULATED robot (the
      controllers keep the URDF's)
  com_offset:
    default: "0,0,0"
    description: sim_bridge; DX,DY,DZ [m], each in [-0.05, 0.05], added to every body's CoM (body frame) in
      the SIMULATED robot
  friction:
    default: scenario
    description: sim_bridge; ground friction coefficient in [0.1, 2], or scenario = the scenario file's
  sensor_noise:
    default: config
    description: sim_bridge; S in [0, 10] = S x the reference sensor noise level (IMU, encoders, joint
      torques, F/T), or config = physics.yaml's noise (none in the shipped file)

  bus_file:
    default: ""
    description: hw_bridge and drive_emulator (bridge=can); the CAN bus plan (YAML), "" = the shipped
      hw_bridge/canopen/config/toro_buses.yaml; a relative path is relative to the current directory

  qos_file:
    default: ../qos/toro_qos.xml
    env: FASTRTPS_DEFAULT_PROFILES_FILE
    description: Fast DDS XML profiles; a relative path is relative to this profile's folder

  realtime_scheduling:
    default: "off"
    choices: ["on", "off"]
    description: on = apply every process's scheduling entry (SCHED_FIFO priority, CPU affinity,
      mlockall); off = ignore them, every process inherits the launcher's scheduling. Needs root,
      CAP_SYS_NICE (+ CAP_IPC_LOCK for mlockall) or RLIMIT_RTPRIO/RLIMIT_MEMLOCK; when refused the
      process runs with normal scheduling, its log says so and launch.json records what it got

  bridge_cpus:
    default: "0"
    env: TORO_BRIDGE_CPUS
    description: realtime_scheduling=on; the CPUs of the bridge (sim_bridge, hw_bridge), comma-separated
      indices, --set bridge_cpus= (empty) = not pinned (an empty TORO_BRIDGE_CPUS counts as unset); the
      drive emulator, a stand-in for the drives, is never pinned
  chain_cpus:
    default: "1"
    env: TORO_CHAIN_CPUS
    description: realtime_scheduling=on; the CPUs of the controllers (state_estimator, dcm_planner,
      cam_optimizer, wbc; pd_hold), comma-separated indices, --set chain_cpus= (empty) = not pinned

  security:
    default: "off"
    choices: ["on", "off"]
    env: TORO_SECURITY
    description: on = DDS Security (deploy/security/README.md), every process authenticates with its own
      identity security_dir/<process>, only what its permissions grant is published or read, topics are
      encrypted; off = open participants, exactly as without these variables
  security_dir:
    default: runs/security
    env: TORO_SECURITY_DIR
    description: security=on; the credentials folder (CA, governance, one identity per process and the
      operator's, for toro_topic --security DIR/operator); relative to the current directory
  security_setup:
    default: ../security/make_security.sh
    description: security=on; run by the launcher with security_dir before anything starts (idempotent, it
      makes only what is missing); relative to this profile's folder; "" = the folder must be complete

run_dir: runs/${utc_timestamp}_${bridge}_${scenario:slug}_${mode}
qos_profiles_file: ${qos_file}
# Read by common/dds's Participant: the participant profile and, with server, whose client it is.
env:
  TORO_DDS_DISCOVERY: "${discovery}"
  TORO_DDS_DISCOVERY_SERVER: "${discovery_address}:${discovery_port}"

defaults:
  restart: never
  max_restarts: 3
  restart_delay_ms: 1000
  stop_timeout_ms: 3000

# Real-time scheduling (with --set realtime_scheduling=on; see deploy/profiles/README.md): every process
# of the tick chain at the same SCHED_FIFO priority 80. Measured on the 2-core machine, the wall stand-up
# on the wall clock (ctest -R StandUpRealtime, 3 runs each): a ladder (bridge 80, wbc/estimator 75,
# planner/cam_optimizer 70) stood up in 1 of 3 (the bridge preempting the chain mid-tick left the
# controllers' feedback late: the push saturation hold fired early, the switch came 30-100 ms late);
# one priority for all (the chain then runs in its data order, like FIFO-equal threads do) stood up in
# 3 of 3 with the switch at 0.321 s, lockstep's 0.320 s. On a robot PC with a core per stage a ladder may
# pay off again: measure before changing.
# All below 99 (kernel watchdog/migration threads) and above PREEMPT_RT's default IRQ-thread priority 50:
# on the robot PC raise the CAN adapter's IRQ threads above the bridge (~85), it waits on them. Fast DDS threads
# inherit their process's priority. mlockall everywhere: no page fault in the control loop (MCL_FUTURE
# also locks each thread's whole stack: budget ~10 MB per thread).
# CPUs (bridge_cpus, chain_cpus): the bridge on one core, the four controllers on another. The chain is
# sequential (estimator -> planner -> cam_optimizer -> wbc) and, with lockstep_command_delay 1 and in
# realtime, runs while the bridge steps the plant: a core each for the two. Measured on the 2-core
# machine against the same FIFO entries unpinned (test/bench/PROFILE.md, "CPU placement"): lockstep
# tick_cost 2620-3439 against 2287-3336 ticks/s and 523-667 against 566-758 CPU us/tick in interleaved
# pairs, the bridge's over-step 42-49 against 57-86 us; realtime standing 60 s, the bridge's wake-up
# lateness p99 0.40-0.44 against 22-55 ms (ticks without a fresh command not clearly fewer: 1.3 and 2.1 %
# against 4.8 and 1.6 %, the VM's stalls). Not with bridge=can on 2 cores: the drive emulator (the drives' stand-in)
# needs most of a core of its own and is not pinned; the robot plan ran 796/878 cycles/s pinned against
# 937/939 unpinned (948 with no controller at all: the emulator alone misses the 1 ms cycle here), so
# pass bridge_cpus= chain_cpus= there. On a robot PC with isolated cores (isolcpus=2,3 nohz_full=2,3):
# bridge_cpus=2, chain_cpus=3 (a CPU the machine does not have is an error at start-up, naming the
# process; "" pins nothing).
#
# Started in this order; stopped in the reverse order. The bridge comes last so every subscriber is
# up when the first RobotState is published, and it is stopped first so nothing drives the robot
# while the controllers go away.
processes:
  # Fast DDS's discovery server (Debian's fastdds-tools), started first so the others find it at once;
  # server id 0 = the first entry of TORO_DDS_DISCOVERY_SERVER. It keeps no state worth a restart policy
  # of its own: a restarted server is found again by every client within its clientAnnouncementPeriod.
  - name: discovery_server
    description: Fast DDS Discovery Server for the stack across computers
    when: [discovery == server, host != control]
    exe: /usr/bin/fast-discovery-server
    args: [-i, "0", -l, "${discovery_address}", -p, "${discovery_port}"]

  - name: drive_emulator
    description: emulated CiA 402 drives on the CAN bus, for hw_bridge tests on this machine
    when: [bridge == can, host != control]
    scheduling: {policy: fifo, priority: 80, mlockall: true}
    exe: drive_emulator
    # Runs the user-space bus hubs (<run_dir>/can) and the plant of the scenario (plant=placeholder: no Bullet).
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}",
           --config, "${bus_file}", --set, "plant=${plant}"]

  - name: state_estimator
    when: [controller == chain, host != robot]
    scheduling: {policy: fifo, priority: 80, cpus: "${chain_cpus}", mlockall: true}
    exe: state_estimator
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}",
           --set, "source=${estimator_source}", --set, "lockstep_command_delay=${lockstep_command_delay}"]

  - name: dcm_planner
    when: [controller == chain, host != robot]
    scheduling: {policy: fifo, priority: 80, cpus: "${chain_cpus}", mlockall: true}
    exe: dcm_planner
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}",
           --set, "standup_start=${standup_start}", --config, "${planner_config}"]

  - name: cam_optimizer
    when: [controller == chain, host != robot]
    scheduling: {policy: fifo, priority: 80, cpus: "${chain_cpus}", mlockall: true}
    exe: cam_optimizer
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}"]

  - name: wbc
    when: [controller == chain, host != robot]
    scheduling: {policy: fifo, priority: 80, cpus: "${chain_cpus}", mlockall: true}
    exe: wbc
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}"]

  - name: pd_hold
    description: TEST FIXTURE standing in for the controller chain
    when: [controller == pd_hold, host != robot]
    scheduling: {policy: fifo, priority: 80, cpus: "${chain_cpus}", mlockall: true}
    exe: pd_hold
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}"]

  - name: sim_bridge
    when: [bridge == sim, host != control]
    role: main
    scheduling: {policy: fifo, priority: 80, cpus: "${bridge_cpus}", mlockall: true}
    exe: sim_bridge
    start_delay_ms: 300
    stop_timeout_ms: 5000
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}",
           --ticks, "${ticks}", --set, "plant=${plant}", --set, "push=${push}",
           --set, "realtime_max_lag=${realtime_max_lag}", --set, "lockstep_command_delay=${lockstep_command_delay}",
           --set, "start_com_dx=${start_com_dx}",
           --set, "mass_scale=${mass_scale}", --set, "com_offset=${com_offset}", --set, "friction=${friction}",
           --set, "sensor_noise=${sensor_noise}"]

  - name: hw_bridge
    when: [bridge == can, host != control]
    role: main
    scheduling: {policy: fifo, priority: 80, cpus: "${bridge_cpus}", mlockall: true}
    exe: hw_bridge
    start_delay_ms: 300
    # The bridge ramps the drives to joint damping before it exits: give it time.
    stop_timeout_ms: 5000
    args: [--domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}", --scenario, "${scenario}",
           --ticks, "${ticks}", --config, "${bus_file}", --set, "realtime_max_lag=${realtime_max_lag}"]
