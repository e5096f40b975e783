# deploy/viewer: the browser replay viewer of a run folder (node + npm packages from package-lock.json;
# nothing to build). Its tests need Debian's nodejs, npm and chromium; without them they are skipped.
if(TORO_BUILD_TESTS)
  add_test(NAME viewer_unit_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/viewer_ctest.sh unit)
  set_tests_properties(viewer_unit_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 LABELS viewer
                       RESOURCE_LOCK toro_viewer_node_modules)
  # Makes a 600-tick lockstep wall run with the built processes, then drives the page in headless
  # Chromium. Needs toro_launch sim_bridge state_estimator dcm_planner cam_optimizer wbc built.
  add_test(NAME viewer_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/viewer_ctest.sh browser ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   ${CMAKE_CURRENT_BINARY_DIR}/viewer_test)
  set_tests_properties(viewer_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 LABELS viewer RUN_SERIAL TRUE
                       RESOURCE_LOCK toro_viewer_node_modules)
endif()
