# toro_recording: per-tick CSV recording safe to call from control loops.
add_library(toro_recording STATIC src/csv_recorder.cpp)
target_include_directories(toro_recording PUBLIC include)
target_link_libraries(toro_recording PUBLIC Threads::Threads)
toro_set_warnings(toro_recording)

if(TORO_BUILD_TESTS)
  toro_add_gtest(recording_test SOURCES test/csv_recorder_test.cpp LIBS toro_recording toro_test_support)
endif()
