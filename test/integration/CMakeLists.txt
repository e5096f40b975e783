# Multi-process integration tests: they need the launcher and every process executable.
if(TORO_BUILD_TESTS AND TARGET toro_launch)
  add_library(toro_test_harness STATIC harness.cpp)
  target_link_libraries(toro_test_harness PUBLIC GTest::gtest)
  target_compile_definitions(toro_test_harness PRIVATE TORO_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  target_link_libraries(toro_test_harness PUBLIC toro_core)
  toro_set_warnings(toro_test_harness)

  # freshDir's folders: removed after a passing program, kept and named after a failing one.
  add_executable(harness_selftest harness_selftest.cpp)
  target_link_libraries(harness_selftest PRIVATE toro_test_harness GTest::gtest GTest::gtest_main)
  toro_set_warnings(harness_selftest)
  add_test(NAME harness_selftest.RunFoldersOutliveOnlyAFailure
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/harness_selftest.sh $<TARGET_FILE:harness_selftest>)
  set_tests_properties(harness_selftest.RunFoldersOutliveOnlyAFailure PROPERTIES TIMEOUT 60)

  toro_add_gtest(integration_chain_test SOURCES chain_test.cpp LIBS toro_test_harness toro_dds TIMEOUT 240 SERIAL
                 LABELS integration)
  add_dependencies(integration_chain_test toro_launch sim_bridge state_estimator dcm_planner cam_optimizer wbc)
  toro_add_gtest(integration_bridge_test SOURCES bridge_test.cpp LIBS toro_test_harness toro_dds TIMEOUT 300 SERIAL
                 LABELS integration)
  add_dependencies(integration_bridge_test toro_launch sim_bridge pd_hold)
  toro_add_gtest(integration_balance_test SOURCES balance_test.cpp LIBS toro_test_harness TIMEOUT 900 SERIAL
                 LABELS integration)
  add_dependencies(integration_balance_test toro_launch toro_report sim_bridge state_estimator dcm_planner
                   cam_optimizer wbc)
  toro_add_gtest(integration_standup_test SOURCES standup_test.cpp LIBS toro_test_harness toro_model toro_dds TIMEOUT 900
                 SERIAL LABELS integration)
  target_compile_definitions(integration_standup_test PRIVATE TORO_URDF_PATH="${TORO_URDF_PATH}")
  add_dependencies(integration_standup_test toro_launch toro_report toro_topic sim_bridge state_estimator dcm_planner
                   cam_optimizer wbc)
  # DDS Security through the real processes (skips itself without the Fast DDS plugins or openssl).
  toro_add_gtest(integration_security_test SOURCES security_test.cpp LIBS toro_test_harness toro_dds ${CMAKE_DL_LIBS}
                 TIMEOUT 600 SERIAL LABELS integration)
  add_dependencies(integration_security_test toro_launch toro_report toro_topic sim_bridge state_estimator dcm_planner
                   cam_optimizer wbc)
  # The stack on two hosts: network namespaces, a veth link, fast-discovery-server (skips itself where
  # namespaces cannot be made).
  toro_add_gtest(integration_two_hosts_test SOURCES two_hosts_test.cpp LIBS toro_test_harness toro_bridge_core TIMEOUT 300
                 SERIAL LABELS integration)
  add_dependencies(integration_two_hosts_test toro_launch sim_bridge state_estimator dcm_planner cam_optimizer wbc)
  if(TARGET hw_bridge AND TARGET drive_emulator)
    add_dependencies(integration_balance_test hw_bridge drive_emulator)
    add_dependencies(integration_standup_test hw_bridge drive_emulator)
  endif()
endif()
