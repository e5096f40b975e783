# toro_qp: dense Goldfarb-Idnani QP solver (no third-party QP library is packaged in Debian bookworm).
add_library(toro_qp src/qp_solver.cpp)
add_library(toro::qp ALIAS toro_qp)
target_include_directories(toro_qp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(toro_qp PUBLIC Eigen3::Eigen PRIVATE toro_core_headers)
target_compile_features(toro_qp PUBLIC cxx_std_20)
toro_set_warnings(toro_qp)

if(TORO_BUILD_TESTS)
  add_library(toro_qp_test_support STATIC test/qp_test_support.cpp)
  target_include_directories(toro_qp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(toro_qp_test_support PUBLIC toro_qp)
  toro_set_warnings(toro_qp_test_support)

  toro_add_gtest(qp_solver_test SOURCES test/qp_solver_test.cpp LIBS toro_qp_test_support TIMEOUT 120
                 LABELS qp)
  # Own executable: it interposes malloc/free to count allocations made inside solve().
  toro_add_gtest(qp_alloc_test SOURCES test/qp_alloc_test.cpp LIBS toro_qp_test_support toro_alloc_counter TIMEOUT 60
                 LABELS qp)
  # Long random campaign, run by hand (not registered with ctest).
  add_executable(qp_stress test/qp_stress.cpp)
  target_link_libraries(qp_stress PRIVATE toro_qp_test_support)
  toro_set_warnings(qp_stress)
endif()

if(TORO_BUILD_BENCHMARKS)
  add_executable(qp_bench bench/qp_bench.cpp)
  target_link_libraries(qp_bench PRIVATE toro_qp benchmark::benchmark)
  toro_set_warnings(qp_bench)
endif()
