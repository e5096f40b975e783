# toro_can: CAN / CAN FD bus layer (SocketCAN + user-space bus). Knows nothing of CANopen or DDS.
add_library(toro_can
  src/frame.cpp
  src/error_frame.cpp
  src/can_bus.cpp
  src/socketcan_bus.cpp
  src/userspace_bus.cpp
  src/memory_bus.cpp)
target_include_directories(toro_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_can PUBLIC Threads::Threads PRIVATE toro_core_headers)
target_compile_features(toro_can PUBLIC cxx_std_20)
set_target_properties(toro_can PROPERTIES POSITION_INDEPENDENT_CODE ON)
toro_set_warnings(toro_can)

add_executable(toro_can_hub tools/can_hub_main.cpp)
target_link_libraries(toro_can_hub PRIVATE toro_can)
toro_set_warnings(toro_can_hub)

if(TORO_BUILD_TESTS)
  toro_add_gtest(can_frame_test SOURCES test/can_frame_test.cpp LIBS toro_can TIMEOUT 60 LABELS can)
  toro_add_gtest(can_socketcan_test SOURCES test/can_socketcan_test.cpp LIBS toro_can TIMEOUT 60 LABELS can)
  toro_add_gtest(can_userspace_test SOURCES test/can_userspace_test.cpp LIBS toro_can toro_alloc_counter TIMEOUT 120
                 LABELS can)
endif()
