# hw_bridge: the robot's CAN buses (CANopen CiA 402 drives, IMU, F/T) on the DDS bus; realtime only.
add_library(toro_hw_bridge_support STATIC src/bus_setup.cpp)
target_include_directories(toro_hw_bridge_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_hw_bridge_support PUBLIC toro_canopen toro_core)
target_compile_definitions(toro_hw_bridge_support PRIVATE
                           TORO_HW_DEFAULT_BUS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/../canopen/config/toro_buses.yaml")
toro_set_warnings(toro_hw_bridge_support)

add_executable(hw_bridge main.cpp)
target_link_libraries(hw_bridge PRIVATE toro_bridge_node toro_hw_backend)
toro_set_warnings(hw_bridge)

if(TORO_BUILD_TESTS)
  # Real processes (hw_bridge, drive_emulator, the pd_hold fixture) on user-space CAN buses and DDS.
  toro_add_gtest(hw_bridge_integration_test
                 SOURCES test/hw_bridge_integration_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../../test/integration/harness.cpp
                 LIBS toro_dds toro_hw_bridge_support TIMEOUT 300 SERIAL LABELS integration)
  target_include_directories(hw_bridge_integration_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../test/integration)
  target_compile_definitions(hw_bridge_integration_test PRIVATE TORO_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(hw_bridge_integration_test hw_bridge drive_emulator pd_hold toro_launch)
endif()

if(TORO_BUILD_BENCHMARKS)
  # Bridge cycle against the drive_emulator process (not in ctest; plain program, bounded run time).
  add_executable(hw_bridge_bench bench/hw_bridge_bench.cpp)
  target_link_libraries(hw_bridge_bench PRIVATE toro_hw_bridge_support)
  target_compile_definitions(hw_bridge_bench PRIVATE TORO_HW_BENCH_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(hw_bridge_bench drive_emulator)
  toro_set_warnings(hw_bridge_bench)
endif()
