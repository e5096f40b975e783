# toro_sim_truth_msg: ground truth -> toro/ground_truth sample (header only; sim_bridge and drive_emulator).
add_library(toro_sim_truth_msg INTERFACE)
target_include_directories(toro_sim_truth_msg INTERFACE include)
target_link_libraries(toro_sim_truth_msg INTERFACE toro_node toro_sim_plant)

add_executable(sim_bridge main.cpp)
target_link_libraries(sim_bridge PRIVATE toro_node toro_bridge_core toro_sim_plant toro_sim_world toro_recording
                                         toro_sim_truth_msg)
toro_set_warnings(sim_bridge)

if(TORO_BUILD_TESTS)
  # Bad --set push values are refused at start-up with exit code 2 and a message naming the value.
  set(_cli ${TORO_SOURCE_DIR}/services/wbc/test/check_node_cli.cmake)
  set(_push_cases
      "bad_format|1:100,0,0|expected START_S:FX,FY,FZ:DURATION_S"
      "bad_force|1:100,0:0.1|force needs three components"
      "nan_force|1:nan,0,0:0.1|is not a finite number"
      "negative_duration|1:100,0,0:-0.1|duration in .0, 60. s"
      "unknown_frame|1:100,0,0:0.1:no_such_link|no such robot frame")
  foreach(_case IN LISTS _push_cases)
    string(REPLACE "|" ";" _parts "${_case}")
    list(GET _parts 0 _name)
    list(GET _parts 1 _value)
    list(GET _parts 2 _regex)
    add_test(NAME sim_bridge_push_${_name}
             COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sim_bridge>;--domain;231;--set;push=${_value}"
                     -DEXPECT_RC=2 "-DEXPECT_REGEX=${_regex}" -P ${_cli})
    set_tests_properties(sim_bridge_push_${_name} PROPERTIES TIMEOUT 60 LABELS sim)
  endforeach()
endif()
