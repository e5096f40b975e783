# wbc: algorithm library (no DDS) + thin node.
add_library(toro_wbc STATIC src/controller.cpp)
target_include_directories(toro_wbc PUBLIC include)
target_link_libraries(toro_wbc PUBLIC toro_core)
toro_set_warnings(toro_wbc)

add_executable(wbc node/main.cpp)
target_link_libraries(wbc PRIVATE toro_wbc toro_node)
toro_set_warnings(wbc)

if(TORO_BUILD_TESTS)
  toro_add_gtest(wbc_test SOURCES test/controller_test.cpp LIBS toro_wbc)
endif()
