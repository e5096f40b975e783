# drive_emulator: plays the CAN devices of the bus plan on user-space buses, backed by the Bullet world.
add_executable(drive_emulator main.cpp)
target_link_libraries(drive_emulator PRIVATE toro_hw_bridge_support toro_node toro_recording toro_sim_world toro_sim_plant
                                             toro_sim_truth_msg)
toro_set_warnings(drive_emulator)
