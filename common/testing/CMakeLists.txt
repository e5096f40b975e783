# toro_alloc_counter: the one malloc-counting hook of the no-allocation tests (tests only). An OBJECT
# library, so that its interposed malloc & co. are always linked into the test executable.
# toro_test_support: the one helper per test need shared by the tests of every component (reading a
# shipped file, editing a document, a scratch folder, the message of a thrown error, a bounded wait).
# toro_robot_postures: the real robot and its solved postures (tests and benchmarks of the controllers;
# no gtest).
if(TORO_BUILD_TESTS)
  add_library(toro_alloc_counter OBJECT src/alloc_counter.cpp src/alloc_counter_selftest.cpp)
  target_include_directories(toro_alloc_counter PUBLIC include)
  target_link_libraries(toro_alloc_counter PUBLIC GTest::gtest)
  toro_set_warnings(toro_alloc_counter)

  add_library(toro_test_support STATIC src/files.cpp)
  target_include_directories(toro_test_support PUBLIC include)
  target_link_libraries(toro_test_support PUBLIC GTest::gtest)
  toro_set_warnings(toro_test_support)
endif()

if(TORO_BUILD_TESTS OR TORO_BUILD_BENCHMARKS)
  add_library(toro_robot_postures STATIC src/robot_postures.cpp)
  target_include_directories(toro_robot_postures PUBLIC include)
  target_link_libraries(toro_robot_postures PUBLIC toro_model PRIVATE toro_posture)
  target_compile_definitions(toro_robot_postures PRIVATE TORO_URDF_PATH="${TORO_URDF_PATH}"
                             TORO_POSTURE_SCENARIO_DIR="${TORO_POSTURE_SCENARIO_DIR}")
  toro_set_warnings(toro_robot_postures)
endif()
