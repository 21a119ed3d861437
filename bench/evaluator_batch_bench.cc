// The C++ side of the Python batch comparison (bench/python_batch_bench.py):
// Evaluator::EvaluateBatch on the 256 candidates of BM_Batch256 (T_C and k1 of
// the paper's hybrid on the unit step), on 1 and 2 threads.
//   build/scaratune_batch_bench [--benchmark_repetitions=5 ...]
// Counter cost_sum: the sum of the batch's costs, which the Python side checks
// it reproduces (the same candidates, the same costs).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/study/spec.h"

namespace {

// Rows (T_C, k1_1, k1_2) in the order of the study's tuning parameters;
// python_batch_bench.py builds the same rows.
std::vector<std::vector<double>> Candidates() {
  std::vector<std::vector<double>> out;
  for (int i = 0; i < 256; ++i) {
    const double k1 = 500.0 + 50.0 * (i / 16);
    out.push_back({0.05 + 0.55 * (i % 16) / 15.0, k1, k1});
  }
  return out;
}

void BM_EvaluatorBatch256(benchmark::State& state) {
  static const scaratune::Study study = scaratune::LoadStudy(SCARATUNE_SOURCE_DIR "/bench/hybrid_step_batch.json");
  static const scaratune::Evaluator evaluator(study);
  static const std::vector<std::vector<double>> candidates = Candidates();
  const scaratune::ThreadExecutor executor(static_cast<int>(state.range(0)));
  double cost_sum = 0.0;
  for (auto _ : state) {
    const std::vector<scaratune::CostResult> results = evaluator.EvaluateBatch(candidates, executor);
    cost_sum = 0.0;
    for (const auto& r : results) cost_sum += r.cost;
    benchmark::DoNotOptimize(cost_sum);
  }
  state.counters["cost_sum"] = cost_sum;
  state.counters["candidates_per_s"] =
      benchmark::Counter(256.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EvaluatorBatch256)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
