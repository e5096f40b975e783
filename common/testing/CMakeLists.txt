# toro_alloc_counter: the one malloc-counting hook of the no-allocation tests (tests only). An OBJECT
# library, so that its interposed malloc & co. are always linked into the test executable.
if(TORO_BUILD_TESTS)
  add_library(toro_alloc_counter OBJECT src/alloc_counter.cpp)
  target_include_directories(toro_alloc_counter PUBLIC include)
  toro_set_warnings(toro_alloc_counter)
endif()
