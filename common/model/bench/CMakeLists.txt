# model_bench: Google Benchmark timings of toro_model on toro.urdf (not registered with ctest).
add_executable(model_bench model_bench.cpp)
target_link_libraries(model_bench PRIVATE toro_model benchmark::benchmark)
target_compile_definitions(model_bench PRIVATE TORO_SOURCE_DIR_FOR_BENCH="${TORO_SOURCE_DIR}")
toro_set_warnings(model_bench)
