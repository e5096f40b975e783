# Test profile for launch_launcher_test: real-time scheduling entries on fake services.
version: 1
name: launch-test-sched
variables:
  domain: {default: 0, type: int, min: 0, max: 232, env: TORO_DOMAIN_ID}
  ticks: {default: 40, type: int, min: 0}
  realtime_scheduling: {default: "off", choices: ["on", "off"]}
  rt_cpus: {default: "0"}
qos_profiles_file: qos/test_qos.xml
defaults:
  stop_timeout_ms: 2000
processes:
  - name: plain
    exe: launch_fake_service
    args: [--name, plain, --run-dir, "${run_dir}"]
  - name: rt
    role: main
    scheduling: {policy: fifo, priority: 10, cpus: "${rt_cpus}", mlockall: true}
    exe: launch_fake_service
    args: [--name, rt, --run-dir, "${run_dir}", --ticks, "${ticks}"]
