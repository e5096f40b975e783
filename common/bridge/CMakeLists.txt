# toro_bridge_core: the bridge's decisions shared by every back-end (command checks, the safe-mode latch,
# the lockstep wait and the realtime watchdog, the output to apply) and the back-end interface. No DDS.
add_library(toro_bridge_core STATIC src/safety.cpp src/core.cpp)
target_include_directories(toro_bridge_core PUBLIC include)
target_link_libraries(toro_bridge_core PUBLIC toro_core)
toro_set_warnings(toro_bridge_core)

# toro_bridge_node: the bridge process around a back-end (DDS, recordings, health, the loop), and the
# ground-truth message shared with the drive emulator.
add_library(toro_bridge_node STATIC src/bridge_node.cpp)
target_link_libraries(toro_bridge_node PUBLIC toro_bridge_core toro_node toro_recording)
toro_set_warnings(toro_bridge_node)

if(TORO_BUILD_TESTS)
  toro_add_gtest(bridge_safety_test SOURCES test/safety_test.cpp LIBS toro_bridge_core)
  toro_add_gtest(bridge_core_test SOURCES test/core_test.cpp LIBS toro_bridge_core)
endif()
