# toro_drive_emulator: the CAN devices of the bus plan on user-space buses, backed by the Bullet world.
add_library(toro_drive_emulator STATIC src/drive_emulator.cpp src/emulator_settings.cpp)
target_include_directories(toro_drive_emulator PUBLIC include)
target_link_libraries(toro_drive_emulator PUBLIC toro_hw_bridge_support toro_node toro_recording toro_sim_world
                                                 toro_sim_plant toro_bridge_node)
toro_set_warnings(toro_drive_emulator)

# drive_emulator: thin wiring around the library.
add_executable(drive_emulator main.cpp)
target_link_libraries(drive_emulator PRIVATE toro_drive_emulator)
toro_set_warnings(drive_emulator)
