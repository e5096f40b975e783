# toro_hw_backend: the CAN back-end of the bridge core (the CANopen master behind bridge::BridgeBackend),
# hw_bridge's --set settings and its bus plan.
add_library(toro_hw_backend STATIC src/hw_backend.cpp src/hw_feedback.cpp src/hw_settings.cpp)
target_include_directories(toro_hw_backend PUBLIC include)
target_link_libraries(toro_hw_backend PUBLIC toro_bridge_core toro_hw_bridge_support toro_recording)
toro_set_warnings(toro_hw_backend)

if(TORO_BUILD_TESTS)
  toro_add_gtest(hw_settings_test SOURCES test/settings_test.cpp LIBS toro_hw_backend toro_drive_emulator)
endif()
