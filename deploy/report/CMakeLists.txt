add_executable(toro_report main.cpp)
toro_set_warnings(toro_report)
