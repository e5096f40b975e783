# state_estimator: algorithm library (no DDS) + thin node + tests + benchmark.

set(_toro_se_config ${CMAKE_CURRENT_SOURCE_DIR}/config/estimator.yaml)

add_library(toro_state_estimator STATIC src/estimator.cpp src/com_observer.cpp src/config.cpp src/diagnostics.cpp
            src/wbc_feedback.cpp)
target_include_directories(toro_state_estimator PUBLIC include)
target_link_libraries(toro_state_estimator PUBLIC toro_core toro_model toro_recording Eigen3::Eigen)
toro_set_warnings(toro_state_estimator)

toro_add_service_node(state_estimator LIBRARY toro_state_estimator
                      DEFINITIONS TORO_ESTIMATOR_DEFAULT_URDF="${TORO_URDF_PATH}"
                                  TORO_ESTIMATOR_DEFAULT_CONFIG="${_toro_se_config}")

if(TORO_BUILD_TESTS)
  set(_toro_se_defs TORO_URDF_PATH="${TORO_URDF_PATH}" TORO_ESTIMATOR_CONFIG="${_toro_se_config}")
  toro_add_gtest(state_estimator_test
                 SOURCES test/estimator_test.cpp test/observer_test.cpp test/config_test.cpp
                         test/diagnostics_test.cpp test/synthetic_robot.cpp test/convert_test.cpp
                 LIBS toro_state_estimator_convert toro_posture toro_test_support TIMEOUT 120 LABELS state_estimator)
  target_compile_definitions(state_estimator_test PRIVATE ${_toro_se_defs})
  # Separate executable: it interposes malloc for the whole process.
  toro_add_gtest(state_estimator_alloc_test SOURCES test/alloc_test.cpp test/synthetic_robot.cpp
                 LIBS toro_state_estimator toro_posture toro_alloc_counter toro_test_support TIMEOUT 120 LABELS state_estimator)
  target_compile_definitions(state_estimator_alloc_test PRIVATE ${_toro_se_defs})
endif()

if(TORO_BUILD_BENCHMARKS)
  add_executable(state_estimator_bench bench/estimator_bench.cpp test/synthetic_robot.cpp)
  target_include_directories(state_estimator_bench PRIVATE test)
  target_link_libraries(state_estimator_bench PRIVATE toro_state_estimator toro_posture benchmark::benchmark)
  target_compile_definitions(state_estimator_bench PRIVATE
                             TORO_URDF_PATH="${TORO_URDF_PATH}" TORO_ESTIMATOR_CONFIG="${_toro_se_config}")
  toro_set_warnings(state_estimator_bench)
endif()
