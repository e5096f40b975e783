# cam_optimizer: algorithm library (no DDS) + thin node.
add_library(toro_cam_optimizer STATIC src/optimizer.cpp)
target_include_directories(toro_cam_optimizer PUBLIC include)
target_link_libraries(toro_cam_optimizer PUBLIC toro_core)
toro_set_warnings(toro_cam_optimizer)

add_executable(cam_optimizer node/main.cpp)
target_link_libraries(cam_optimizer PRIVATE toro_cam_optimizer toro_node)
toro_set_warnings(cam_optimizer)

if(TORO_BUILD_TESTS)
  toro_add_gtest(cam_optimizer_test SOURCES test/optimizer_test.cpp LIBS toro_cam_optimizer)
endif()
