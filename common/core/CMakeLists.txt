find_package(CLI11 CONFIG REQUIRED)
# GLOBAL: toro_core links yaml-cpp privately, and its users in other folders link it through toro_core.
if(NOT TARGET yaml-cpp)
  find_package(yaml-cpp REQUIRED GLOBAL)
endif()

add_library(toro_core STATIC src/shutdown.cpp src/step_stats.cpp src/node_options.cpp src/params.cpp
                      src/json_number.cpp)
target_include_directories(toro_core PUBLIC include)
target_link_libraries(toro_core PRIVATE CLI11::CLI11 yaml-cpp)
target_compile_definitions(toro_core PUBLIC TORO_SOURCE_DIR="${TORO_SOURCE_DIR}")
toro_set_warnings(toro_core)
# The header-only part (enum_table.hpp) for libraries that link nothing else of toro_core (toro_qp, toro_can).
add_library(toro_core_headers INTERFACE)
target_include_directories(toro_core_headers INTERFACE include)

if(TORO_BUILD_TESTS)
  toro_add_gtest(core_test SOURCES test/core_test.cpp test/params_test.cpp LIBS toro_core toro_test_support)
endif()
