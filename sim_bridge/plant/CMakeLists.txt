# toro_sim_plant: the Plant interface of the sim bridge and the PLACEHOLDER joint plant.
add_library(toro_sim_plant STATIC src/placeholder_plant.cpp src/truth_columns.cpp)
target_include_directories(toro_sim_plant PUBLIC include)
target_link_libraries(toro_sim_plant PUBLIC toro_core toro_bridge_core)
toro_set_warnings(toro_sim_plant)

if(TORO_BUILD_TESTS)
  toro_add_gtest(sim_placeholder_plant_test SOURCES test/placeholder_plant_test.cpp LIBS toro_sim_plant)
endif()
