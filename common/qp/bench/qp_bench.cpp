// Placeholder until the controller-shaped benchmark lands (next commit).
#include <benchmark/benchmark.h>
static void BM_qp_placeholder(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(state.iterations());
}
BENCHMARK(BM_qp_placeholder);
BENCHMARK_MAIN();
