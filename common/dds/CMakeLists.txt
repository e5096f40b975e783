add_library(toro_dds STATIC src/participant.cpp src/health.cpp)
target_include_directories(toro_dds PUBLIC include)
target_link_libraries(toro_dds PUBLIC toro_idl toro_core)
toro_set_warnings(toro_dds)

if(TORO_BUILD_TESTS)
  toro_add_gtest(dds_test SOURCES test/dds_test.cpp LIBS toro_dds toro_test_support LABELS dds TIMEOUT 120)
endif()
