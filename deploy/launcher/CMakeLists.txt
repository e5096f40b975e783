# toro_launch: the deploy launcher (profiles in deploy/profiles/, schema in deploy/profiles/README.md).
find_package(CLI11 CONFIG REQUIRED)

add_library(toro_launch_lib STATIC src/profile.cpp src/supervisor.cpp)
target_include_directories(toro_launch_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_launch_lib PRIVATE toro_core)
toro_set_warnings(toro_launch_lib)

add_executable(toro_launch src/main.cpp)
target_link_libraries(toro_launch PRIVATE toro_launch_lib CLI11::CLI11)
toro_set_warnings(toro_launch)

if(TORO_BUILD_TESTS)
  add_subdirectory(test)
endif()
