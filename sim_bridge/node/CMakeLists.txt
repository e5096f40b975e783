add_executable(sim_bridge main.cpp)
target_link_libraries(sim_bridge PRIVATE toro_bridge_node toro_sim_backend)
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
  # Bad world knobs (start_com_dx, mass_scale, com_offset, friction, sensor_noise): refused at start-up with
  # exit code 2 and a message naming the key and the value. name|extra arguments (~-separated)|regex
  set(_world_cases
      "start_com_dx_range|--set~start_com_dx=0.2|--set start_com_dx=0.2: expected a CoM x offset .m. in .-0.15, 0.15."
      "start_com_dx_nan|--set~start_com_dx=nan|--set start_com_dx=nan: expected"
      "start_com_dx_malformed|--set~start_com_dx=0.03m|--set start_com_dx=0.03m: expected"
      "mass_scale_low|--set~mass_scale=0.7|--set mass_scale=0.7: expected a mass factor in .0.8, 1.2."
      "mass_scale_inf|--set~mass_scale=inf|--set mass_scale=inf: expected"
      "mass_scale_empty|--set~mass_scale=|--set mass_scale=: expected"
      "com_offset_two|--set~com_offset=0.01,0|--set com_offset=0.01,0: expected DX,DY,DZ"
      "com_offset_four|--set~com_offset=0,0,0,0|--set com_offset=0,0,0,0: expected DX,DY,DZ"
      "com_offset_range|--set~com_offset=0,0.06,0|--set com_offset=0,0.06,0: component y '0.06' is not a finite number in .-0.05, 0.05. m"
      "com_offset_nan|--set~com_offset=nan,0,0|--set com_offset=nan,0,0: component x 'nan'"
      "friction_range|--set~friction=2.5|--set friction=2.5: expected 'scenario' or a ground friction coefficient in .0.1, 2."
      "friction_malformed|--set~friction=high|--set friction=high: expected 'scenario'"
      "friction_no_ground|--scenario~free_floating~--set~friction=0.5|--set friction=0.5: the scenario 'free_floating' .* has no ground"
      "sensor_noise_negative|--set~sensor_noise=-1|--set sensor_noise=-1: expected 'config' or a factor of the reference noise level in .0, 10."
      "sensor_noise_inf|--set~sensor_noise=inf|--set sensor_noise=inf: expected 'config'"
      "placeholder|--set~plant=placeholder~--set~mass_scale=1.1|--set mass_scale: only with the Bullet plant"
      "start_com_dx_spawn|--scenario~hardware_like~--set~start_com_dx=0.15|wall interpenetrates link 'head'.*start CoM x target shifted by 0.15 m")
  foreach(_case IN LISTS _world_cases)
    string(REPLACE "|" ";" _parts "${_case}")
    list(GET _parts 0 _name)
    list(GET _parts 1 _args)
    list(GET _parts 2 _regex)
    string(REPLACE "~" ";" _args "${_args}")
    add_test(NAME sim_bridge_world_${_name}
             COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sim_bridge>;--domain;231;${_args}"
                     -DEXPECT_RC=2 "-DEXPECT_REGEX=${_regex}" -P ${_cli})
    set_tests_properties(sim_bridge_world_${_name} PROPERTIES TIMEOUT 60 LABELS sim)
  endforeach()
endif()
