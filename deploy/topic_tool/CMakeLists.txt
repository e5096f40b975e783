find_package(CLI11 CONFIG REQUIRED)
add_executable(toro_topic main.cpp print.cpp)
target_link_libraries(toro_topic PRIVATE toro_dds CLI11::CLI11)
toro_set_warnings(toro_topic)
