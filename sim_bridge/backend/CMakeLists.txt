# toro_sim_backend: the simulator back-end of the bridge core (a sim::Plant behind bridge::BridgeBackend),
# sim_bridge's --set settings and its plant.
add_library(toro_sim_backend STATIC src/sim_backend.cpp src/sim_settings.cpp)
target_include_directories(toro_sim_backend PUBLIC include)
target_link_libraries(toro_sim_backend PUBLIC toro_bridge_core toro_sim_plant toro_sim_world)
toro_set_warnings(toro_sim_backend)

if(TORO_BUILD_TESTS)
  toro_add_gtest(sim_settings_test SOURCES test/settings_test.cpp LIBS toro_sim_backend)
endif()
