# Multi-process integration tests: they need the launcher and every process executable.
if(TORO_BUILD_TESTS AND TARGET toro_launch)
  toro_add_gtest(integration_chain_test SOURCES chain_test.cpp harness.cpp LIBS toro_dds TIMEOUT 240 SERIAL
                 LABELS integration)
  target_compile_definitions(integration_chain_test PRIVATE TORO_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(integration_chain_test toro_launch sim_bridge state_estimator dcm_planner cam_optimizer wbc)
endif()
