# dcm_planner: algorithm library (no DDS) + thin node.
add_library(toro_dcm_planner STATIC src/planner.cpp)
target_include_directories(toro_dcm_planner PUBLIC include)
target_link_libraries(toro_dcm_planner PUBLIC toro_core)
toro_set_warnings(toro_dcm_planner)

add_executable(dcm_planner node/main.cpp)
target_link_libraries(dcm_planner PRIVATE toro_dcm_planner toro_node)
toro_set_warnings(dcm_planner)

if(TORO_BUILD_TESTS)
  toro_add_gtest(dcm_planner_test SOURCES test/planner_test.cpp LIBS toro_dcm_planner)
endif()
