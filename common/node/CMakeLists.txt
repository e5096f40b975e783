# toro_node: the thin process shell shared by every service and bridge node.
add_library(toro_node STATIC src/runtime.cpp src/stage.cpp)
target_include_directories(toro_node PUBLIC include)
target_link_libraries(toro_node PUBLIC toro_dds toro_core Eigen3::Eigen)
toro_set_warnings(toro_node)

if(TORO_BUILD_TESTS)
  toro_add_gtest(node_stage_test SOURCES test/stage_test.cpp LIBS toro_node)
  toro_add_gtest(node_stage_dds_test SERIAL SOURCES test/stage_dds_test.cpp LIBS toro_node toro_test_support LABELS dds TIMEOUT 60)
endif()
