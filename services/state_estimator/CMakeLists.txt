# state_estimator: algorithm library (no DDS) + thin node.
add_library(toro_state_estimator STATIC src/estimator.cpp)
target_include_directories(toro_state_estimator PUBLIC include)
target_link_libraries(toro_state_estimator PUBLIC toro_core)
toro_set_warnings(toro_state_estimator)

add_executable(state_estimator node/main.cpp)
target_link_libraries(state_estimator PRIVATE toro_state_estimator toro_node)
toro_set_warnings(state_estimator)

if(TORO_BUILD_TESTS)
  toro_add_gtest(state_estimator_test SOURCES test/estimator_test.cpp LIBS toro_state_estimator)
endif()
