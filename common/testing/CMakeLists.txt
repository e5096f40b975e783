# toro_alloc_counter: the one malloc-counting hook of the no-allocation tests (tests only). An OBJECT
# library, so that its interposed malloc & co. are always linked into the test executable.
# toro_test_support: the one helper per test need shared by the tests of every component (reading a
# shipped file, editing a document, a scratch folder, the message of a thrown error).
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
