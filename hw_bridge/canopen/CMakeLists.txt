# toro_canopen: CANopen CiA 301/402 master, device-side drive model (for the drive emulator), bus
# plan (YAML) and bus-load planner. Knows nothing of DDS.
add_library(toro_canopen
  src/cia301.cpp
  src/cia402.cpp
  src/pdo.cpp
  src/sensors.cpp
  src/bus_config.cpp
  src/bus_planner.cpp
  src/sdo_client.cpp
  src/drive_model.cpp
  src/sensor_device.cpp
  src/bus_emulator.cpp
  src/master.cpp)
target_include_directories(toro_canopen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_canopen PUBLIC toro_can toro_core)
target_compile_features(toro_canopen PUBLIC cxx_std_20)
toro_set_warnings(toro_canopen)
set(TORO_CANOPEN_DEFAULT_BUSES ${CMAKE_CURRENT_SOURCE_DIR}/config/toro_buses.yaml CACHE INTERNAL "")

# Fuzz entry point: shared by the libFuzzer target and the gcc corpus-replay test.
add_library(toro_canopen_fuzz_entry STATIC fuzz/fuzz_entry.cpp)
target_include_directories(toro_canopen_fuzz_entry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
target_link_libraries(toro_canopen_fuzz_entry PUBLIC toro_canopen)
toro_set_warnings(toro_canopen_fuzz_entry)

if(TORO_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TORO_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  foreach(t toro_can toro_canopen toro_canopen_fuzz_entry)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  endforeach()
  add_executable(can_frame_fuzz fuzz/can_frame_fuzz.cpp)
  target_link_libraries(can_frame_fuzz PRIVATE toro_canopen_fuzz_entry)
  target_compile_options(can_frame_fuzz PRIVATE -fsanitize=fuzzer,address -fno-omit-frame-pointer)
  target_link_options(can_frame_fuzz PRIVATE -fsanitize=fuzzer,address)
endif()

if(TORO_BUILD_TESTS)
  set(_canopen_test_defs
      TORO_CANOPEN_DEFAULT_BUSES="${CMAKE_CURRENT_SOURCE_DIR}/config/toro_buses.yaml"
      TORO_CANOPEN_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
  foreach(t codec cia402 drive_model sdo_client master bus_config userspace_e2e fuzz_replay)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test/canopen_${t}_test.cpp)
      toro_add_gtest(canopen_${t}_test SOURCES test/canopen_${t}_test.cpp
                     LIBS toro_canopen toro_canopen_fuzz_entry toro_test_support TIMEOUT 120 LABELS canopen)
      target_compile_definitions(canopen_${t}_test PRIVATE ${_canopen_test_defs})
    endif()
  endforeach()
endif()

if(TORO_BUILD_BENCHMARKS)
  add_executable(canopen_bench bench/canopen_bench.cpp)
  target_link_libraries(canopen_bench PRIVATE toro_canopen benchmark::benchmark)
  target_compile_definitions(canopen_bench PRIVATE
                             TORO_CANOPEN_DEFAULT_BUSES="${CMAKE_CURRENT_SOURCE_DIR}/config/toro_buses.yaml")
  toro_set_warnings(canopen_bench)
endif()
