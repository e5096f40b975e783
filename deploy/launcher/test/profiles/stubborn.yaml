# Test profile for launch_launcher_test: a service that ignores SIGINT and leaves a grandchild.
version: 1
variables:
  domain: {default: 0, type: int, env: TORO_DOMAIN_ID}
  ticks: {default: 30, type: int}
processes:
  - name: stubborn
    exe: launch_fake_service
    stop_timeout_ms: 300
    args: [--name, stubborn, --run-dir, "${run_dir}", --ignore-sigint, --spawn-grandchild]
  - name: bad_stopper
    exe: launch_fake_service
    args: [--name, bad_stopper, --run-dir, "${run_dir}", --exit-code-on-stop, "4"]
  - name: main
    role: main
    exe: launch_fake_service
    args: [--name, main, --run-dir, "${run_dir}", --ticks, "${ticks}"]
