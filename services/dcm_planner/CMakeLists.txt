# dcm_planner: algorithm library (no DDS) + thin node + tests.
set(_toro_planner_config_dir ${CMAKE_CURRENT_SOURCE_DIR}/config)

add_library(toro_dcm_planner STATIC src/planner.cpp src/config.cpp src/standup.cpp src/record.cpp)
target_include_directories(toro_dcm_planner PUBLIC include)
target_link_libraries(toro_dcm_planner PUBLIC toro_core)
toro_set_warnings(toro_dcm_planner)

# The one conversion between the node's messages and the library's types (tested on its own).
add_library(toro_dcm_planner_convert STATIC node/convert.cpp)
target_include_directories(toro_dcm_planner_convert PUBLIC node)
target_link_libraries(toro_dcm_planner_convert PUBLIC toro_dcm_planner toro_node)
toro_set_warnings(toro_dcm_planner_convert)

add_executable(dcm_planner node/main.cpp)
target_link_libraries(dcm_planner PRIVATE toro_dcm_planner_convert toro_recording)
target_compile_definitions(dcm_planner PRIVATE TORO_PLANNER_CONFIG_DIR="${_toro_planner_config_dir}")
toro_set_warnings(dcm_planner)

if(TORO_BUILD_TESTS)
  toro_add_gtest(dcm_planner_test SOURCES test/planner_test.cpp test/standup_test.cpp test/convert_test.cpp
                 LIBS toro_dcm_planner_convert TIMEOUT 60 LABELS dcm_planner)
  target_compile_definitions(dcm_planner_test PRIVATE TORO_PLANNER_CONFIG_DIR="${_toro_planner_config_dir}")
endif()
