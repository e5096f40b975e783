# Test profile for launch_launcher_test: fake services standing in for the real ones.
version: 1
name: launch-test-system
variables:
  bridge: {default: sim, choices: [sim, can]}
  mode: {default: lockstep, choices: [lockstep, realtime]}
  scenario: stand
  ticks: {default: 40, type: int, min: 0}
  domain: {default: 0, type: int, min: 0, max: 232, env: TORO_DOMAIN_ID}
  beta_crash_at: {default: 0, type: int, min: 0}
  beta_crash_how: {default: segv}
  beta_crash_runs: {default: -1, type: int}
  beta_burst: {default: 0, type: int, min: 0}
run_dir: runs/${utc_timestamp}_${bridge}_${scenario:slug}_${mode}
qos_profiles_file: qos/test_qos.xml
env:
  FAKE_EXTRA: common-${scenario}
defaults:
  stop_timeout_ms: 2000
  restart_delay_ms: 50
  max_restarts: 2
processes:
  - name: alpha
    exe: launch_fake_service
    args: [--name, alpha, --domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}",
           --scenario, "${scenario}"]
    env:
      FAKE_EXTRA: alpha-${scenario}-${mode}
  - name: beta
    exe: launch_fake_service
    args: [--name, beta, --domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}",
           --scenario, "${scenario}", --crash-at-tick, "${beta_crash_at}", --crash-how, "${beta_crash_how}",
           --crash-runs, "${beta_crash_runs}", --burst, "${beta_burst}"]
  - name: can_only
    when: bridge == can
    exe: launch_fake_service
    args: [--name, can_only, --run-dir, "${run_dir}"]
  - name: sim_main
    when: [bridge == sim, mode != realtime]
    role: main
    start_delay_ms: 20
    exe: launch_fake_service
    args: [--name, sim_main, --domain, "${domain}", --mode, "${mode}", --run-dir, "${run_dir}",
           --scenario, "${scenario}", --ticks, "${ticks}"]
  - name: other_main
    when: [bridge == can]
    role: main
    exe: launch_fake_service
    args: [--name, other_main, --run-dir, "${run_dir}", --ticks, "${ticks}"]
