find_package(CLI11 CONFIG REQUIRED)

add_library(toro_core STATIC src/shutdown.cpp src/step_stats.cpp src/node_options.cpp)
target_include_directories(toro_core PUBLIC include)
target_link_libraries(toro_core PRIVATE CLI11::CLI11)
target_compile_definitions(toro_core PUBLIC TORO_SOURCE_DIR="${TORO_SOURCE_DIR}")
toro_set_warnings(toro_core)

if(TORO_BUILD_TESTS)
  toro_add_gtest(core_test SOURCES test/core_test.cpp LIBS toro_core)
endif()
