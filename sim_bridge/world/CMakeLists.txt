# toro_sim_world: the Bullet world behind toro::sim::Plant (robot, scene, sensors, ground truth, pushes),
# scenario/physics YAML (sim_bridge/config), tests (sim_world_*) and the sim_world_bench benchmark.
if(NOT TARGET PkgConfig::BULLET)
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
endif()
if(NOT TARGET urdfdom::urdfdom_model)
  find_package(urdfdom REQUIRED)
endif()

set(TORO_SIM_CONFIG_DIR ${TORO_SOURCE_DIR}/sim_bridge/config)

add_library(toro_sim_world STATIC src/world_config.cpp src/collision_geometry.cpp src/bullet_world_plant.cpp)
target_include_directories(toro_sim_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_sim_world PUBLIC toro_core toro_sim_plant toro_sim_multibody toro_model Eigen3::Eigen PkgConfig::BULLET
                      PRIVATE toro_posture urdfdom::urdfdom_model)
target_compile_definitions(toro_sim_world PRIVATE TORO_SIM_CONFIG_DIR="${TORO_SIM_CONFIG_DIR}")
toro_set_warnings(toro_sim_world)

if(TORO_BUILD_TESTS)
  toro_add_gtest(sim_world_test SOURCES test/sim_world_test.cpp test/test_support.cpp LIBS toro_sim_world toro_model
                 TIMEOUT 120 LABELS sim)
  target_compile_definitions(sim_world_test PRIVATE TORO_SIM_CONFIG_DIR="${TORO_SIM_CONFIG_DIR}")
  toro_add_gtest(sim_world_config_test SOURCES test/sim_world_config_test.cpp LIBS toro_sim_world TIMEOUT 60 LABELS sim)
  target_compile_definitions(sim_world_config_test PRIVATE TORO_SIM_CONFIG_DIR="${TORO_SIM_CONFIG_DIR}")
endif()

if(TORO_BUILD_BENCHMARKS)
  add_executable(sim_world_bench bench/sim_world_bench.cpp test/test_support.cpp)
  target_link_libraries(sim_world_bench PRIVATE toro_sim_world toro_model benchmark::benchmark)
  target_compile_definitions(sim_world_bench PRIVATE TORO_SIM_CONFIG_DIR="${TORO_SIM_CONFIG_DIR}")
  toro_set_warnings(sim_world_bench)
endif()
