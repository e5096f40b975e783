# Test profile for launch_launcher_test: a second signal cuts a long stop timeout short.
version: 1
variables:
  domain: {default: 0, type: int}
processes:
  - name: stubborn
    exe: launch_fake_service
    stop_timeout_ms: 20000
    args: [--name, stubborn, --run-dir, "${run_dir}", --ignore-sigint]
  - name: main
    role: main
    exe: launch_fake_service
    args: [--name, main, --run-dir, "${run_dir}"]
