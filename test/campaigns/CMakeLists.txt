# The campaigns are separate commands (README.md here), not CI; their analysis code is tested.
if(TORO_BUILD_TESTS AND TORO_BUILD_BENCHMARKS AND TORO_REPORT_PYTHON)
  add_test(NAME realtime_acceptance_test
           COMMAND ${TORO_REPORT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_realtime_acceptance.py
                   $<TARGET_FILE:wake_probe>)
  set_tests_properties(realtime_acceptance_test PROPERTIES TIMEOUT 60)
endif()
