# wbc: passivity-based whole-body controller library toro_wbc (no DDS) + the wbc node.

set(TORO_WBC_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config CACHE PATH "wbc scenario configuration files" FORCE)

add_library(toro_wbc STATIC src/config.cpp src/whole_body_controller.cpp src/tick.cpp)
add_library(toro::wbc ALIAS toro_wbc)
target_include_directories(toro_wbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_wbc PUBLIC toro_model toro_qp toro_core Eigen3::Eigen)
target_compile_features(toro_wbc PUBLIC cxx_std_20)
toro_set_warnings(toro_wbc)

toro_add_service_node(wbc LIBRARY toro_wbc
                      DEFINITIONS TORO_URDF_PATH="${TORO_URDF_PATH}" TORO_WBC_CONFIG_DIR="${TORO_WBC_CONFIG_DIR}")

if(TORO_BUILD_TESTS)
  set(_wbc_test_defs TORO_URDF_PATH="${TORO_URDF_PATH}" TORO_WBC_CONFIG_DIR="${TORO_WBC_CONFIG_DIR}"
                     TORO_POSTURE_SCENARIO_DIR="${TORO_SOURCE_DIR}/common/posture/scenarios")
  add_library(toro_wbc_test_support STATIC test/wbc_test_support.cpp)
  target_include_directories(toro_wbc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(toro_wbc_test_support PUBLIC toro_wbc toro_posture toro_robot_postures)
  target_compile_definitions(toro_wbc_test_support PUBLIC ${_wbc_test_defs})
  toro_set_warnings(toro_wbc_test_support)

  toro_add_gtest(wbc_controller_test SOURCES test/wbc_controller_test.cpp LIBS toro_wbc_test_support TIMEOUT 120
                 LABELS wbc)
  toro_add_gtest(wbc_convert_test SOURCES test/wbc_convert_test.cpp LIBS toro_wbc_test_support toro_wbc_convert
                 TIMEOUT 60 LABELS wbc)
  toro_add_gtest(wbc_config_test SOURCES test/wbc_config_test.cpp LIBS toro_wbc_test_support TIMEOUT 60
                 LABELS wbc)
  # Own executable: it interposes malloc & co. to count allocations made inside step().
  toro_add_gtest(wbc_alloc_test SOURCES test/wbc_alloc_test.cpp LIBS toro_wbc_test_support toro_alloc_counter TIMEOUT 60
                 LABELS wbc)

  # The node refuses bad configuration before touching DDS: exit code 2 and a message naming the input.
  set(_wbc_cli ${CMAKE_CURRENT_SOURCE_DIR}/test/check_node_cli.cmake)
  add_test(NAME wbc_node_missing_config
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:wbc>;--scenario;no_such_scenario" -DEXPECT_RC=2
                   "-DEXPECT_REGEX=config/no_such_scenario.yaml: cannot open" -P ${_wbc_cli})
  add_test(NAME wbc_node_bad_config
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:wbc>;--config;${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt"
                   -DEXPECT_RC=2 "-DEXPECT_REGEX=CMakeLists.txt: " -P ${_wbc_cli})
  add_test(NAME wbc_node_bad_scenario_name
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:wbc>;--scenario;a b" -DEXPECT_RC=2
                   "-DEXPECT_REGEX=--scenario 'a b'" -P ${_wbc_cli})
  set_tests_properties(wbc_node_missing_config wbc_node_bad_config wbc_node_bad_scenario_name
                       PROPERTIES TIMEOUT 60 LABELS wbc)
endif()

if(TORO_BUILD_BENCHMARKS)
  add_executable(wbc_bench bench/wbc_bench.cpp test/wbc_test_support.cpp)
  target_include_directories(wbc_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(wbc_bench PRIVATE toro_wbc toro_posture toro_robot_postures benchmark::benchmark)
  target_compile_definitions(wbc_bench PRIVATE ${_wbc_test_defs})
  toro_set_warnings(wbc_bench)
endif()
