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
endif()
