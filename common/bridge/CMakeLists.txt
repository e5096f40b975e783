# toro_bridge_core: command checks and the safe-mode latch shared by both bridges (no DDS).
add_library(toro_bridge_core STATIC src/safety.cpp)
target_include_directories(toro_bridge_core PUBLIC include)
toro_set_warnings(toro_bridge_core)

if(TORO_BUILD_TESTS)
  toro_add_gtest(bridge_safety_test SOURCES test/safety_test.cpp LIBS toro_bridge_core)
endif()
