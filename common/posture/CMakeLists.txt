# common/posture: toro_posture (whole-body IK for initial postures, YAML scenarios) and the toro_model CLI.
if(NOT TARGET CLI11::CLI11)
  find_package(CLI11 CONFIG REQUIRED)
endif()

# The robot (common/robot is configured after this folder, so its cache variable may not exist yet).
set(TORO_POSTURE_URDF ${TORO_URDF_PATH})
# The scenario files are data installed from the source tree.
set(TORO_POSTURE_SCENARIO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/scenarios CACHE PATH "toro_posture scenario YAML files"
    FORCE)

add_library(toro_posture src/scenario.cpp src/solver.cpp)
target_include_directories(toro_posture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_posture PUBLIC toro_core toro_model Eigen3::Eigen)
set_target_properties(toro_posture PROPERTIES POSITION_INDEPENDENT_CODE ON)
toro_set_warnings(toro_posture)

# The CLI is called toro_model; the target name differs because the library target toro_model exists.
add_executable(toro_model_cli app/toro_model_main.cpp)
set_target_properties(toro_model_cli PROPERTIES OUTPUT_NAME toro_model)
target_link_libraries(toro_model_cli PRIVATE toro_posture toro_model CLI11::CLI11)
toro_set_warnings(toro_model_cli)

if(TORO_BUILD_TESTS)
  set(_posture_test_defs TORO_URDF_PATH="${TORO_POSTURE_URDF}" TORO_POSTURE_SCENARIO_DIR="${TORO_POSTURE_SCENARIO_DIR}")
  toro_add_gtest(posture_scenario_test SOURCES test/posture_scenario_test.cpp LIBS toro_posture toro_test_support TIMEOUT 60
                 LABELS posture)
  target_compile_definitions(posture_scenario_test PRIVATE ${_posture_test_defs})
  if(NOT TARGET urdfdom::urdfdom_model)
    find_package(urdfdom REQUIRED)
  endif()
  # urdfdom only to read the collision primitives for the self-clearance test.
  toro_add_gtest(posture_solver_test SOURCES test/posture_solver_test.cpp LIBS toro_posture toro_model toro_test_support
                 urdfdom::urdfdom_model TIMEOUT 120
                 LABELS posture)
  target_compile_definitions(posture_solver_test PRIVATE ${_posture_test_defs})

  # The CLI on every scenario: exit code 0 and a printed max position residual below 1 mm.
  set(_cli_check ${CMAKE_CURRENT_SOURCE_DIR}/test/check_cli.cmake)
  foreach(_scenario wall chair hardware_like stand)
    add_test(NAME posture_cli_ik_${_scenario}
             COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;ik;${TORO_POSTURE_URDF};${TORO_POSTURE_SCENARIO_DIR}/${_scenario}.yaml"
                     -DEXPECT_RC=0 -DMAX_RESIDUAL=1e-3 -P ${_cli_check})
  endforeach()
  add_test(NAME posture_cli_info_zero
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;info;${TORO_POSTURE_URDF};--posture;zero"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=joints: 27.*total mass: 79\\.2000 kg" -P ${_cli_check})
  add_test(NAME posture_cli_info_stand
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;info;${TORO_POSTURE_URDF};--posture;stand"
                   -DEXPECT_RC=0 -DMAX_RESIDUAL=1e-3 "-DEXPECT_REGEX=CoM height above the soles" -P ${_cli_check})
  add_test(NAME posture_cli_info_scenario
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;info;${TORO_POSTURE_URDF};--posture;${TORO_POSTURE_SCENARIO_DIR}/chair.yaml"
                   -DEXPECT_RC=0 -DMAX_RESIDUAL=1e-3 "-DEXPECT_REGEX=CoM height above the soles: 0\\.8600 m" -P ${_cli_check})
  # Not a scenario: a clear error naming the file, exit code 1.
  add_test(NAME posture_cli_bad_scenario
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;ik;${TORO_POSTURE_URDF};${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt"
                   -DEXPECT_RC=1 "-DEXPECT_REGEX=toro_model: error: .*CMakeLists.txt" -P ${_cli_check})
  add_test(NAME posture_cli_missing_urdf
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;ik;/nonexistent/toro.urdf;${TORO_POSTURE_SCENARIO_DIR}/wall.yaml"
                   -DEXPECT_RC=NONZERO "-DEXPECT_REGEX=/nonexistent/toro.urdf" -P ${_cli_check})
  add_test(NAME posture_cli_bad_posture_flag
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:toro_model_cli>;info;${TORO_POSTURE_URDF};--posture;sitting"
                   -DEXPECT_RC=NONZERO "-DEXPECT_REGEX=sitting" -P ${_cli_check})
  set_tests_properties(posture_cli_ik_wall posture_cli_ik_chair posture_cli_ik_hardware_like posture_cli_ik_stand
                       posture_cli_info_zero posture_cli_info_stand posture_cli_info_scenario posture_cli_bad_scenario posture_cli_missing_urdf
                       posture_cli_bad_posture_flag PROPERTIES TIMEOUT 60 LABELS posture)
endif()
