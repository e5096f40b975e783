# dcm_planner: algorithm library (no DDS) + thin node + tests.
set(_toro_planner_config_dir ${CMAKE_CURRENT_SOURCE_DIR}/config)

add_library(toro_dcm_planner STATIC src/planner.cpp src/config.cpp src/standup.cpp src/record.cpp)
target_include_directories(toro_dcm_planner PUBLIC include)
target_link_libraries(toro_dcm_planner PUBLIC toro_core)
toro_set_warnings(toro_dcm_planner)

toro_add_service_node(dcm_planner LIBRARY toro_dcm_planner
                      DEFINITIONS TORO_PLANNER_CONFIG_DIR="${_toro_planner_config_dir}")

if(TORO_BUILD_TESTS)
  toro_add_gtest(dcm_planner_test SOURCES test/planner_test.cpp test/standup_test.cpp test/convert_test.cpp
                 LIBS toro_dcm_planner_convert toro_test_support TIMEOUT 60 LABELS dcm_planner)
  target_compile_definitions(dcm_planner_test PRIVATE TORO_PLANNER_CONFIG_DIR="${_toro_planner_config_dir}")
endif()
