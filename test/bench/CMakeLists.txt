# Benchmarks of the distributed backbone (not run by ctest).
if(TORO_BUILD_BENCHMARKS)
  add_executable(chain_bench chain_bench.cpp)
  target_link_libraries(chain_bench PRIVATE toro_dds)
  target_compile_definitions(chain_bench PRIVATE TORO_BENCH_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(chain_bench sim_bridge state_estimator dcm_planner cam_optimizer wbc)
  toro_set_warnings(chain_bench)
  # The machine's wake-up latency at real-time priority (whether it can hold the production supervision).
  add_executable(wake_probe wake_probe.cpp)
  toro_set_warnings(wake_probe)
  if(TORO_BUILD_TESTS)
    # Its --cpu is checked against the CPUs the process may run on, not a count of online CPUs: with only
    # CPU c allowed (the first of ctest's own), --cpu c+1 is refused (exit 2) naming the allowed list,
    # before any scheduling change.
    add_test(NAME wake_probe_refuses_a_cpu_outside_its_affinity
             COMMAND sh -c "c=$(taskset -pc $$ | sed 's/.*: *//; s/[,-].*//'); taskset -c $c \"$1\" --cpu $((c + 1)) --seconds 1; echo \"exit=$? allowed=$c\""
                     sh $<TARGET_FILE:wake_probe>)
    set_tests_properties(wake_probe_refuses_a_cpu_outside_its_affinity PROPERTIES TIMEOUT 20
      PASS_REGULAR_EXPRESSION "--cpu ([0-9]+): not a CPU this process may run on \\(([0-9]+)\\)[^\n]*\nexit=2 allowed=")
  endif()
endif()
