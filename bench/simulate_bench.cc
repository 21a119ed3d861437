// Cost of one closed-loop simulation of the paper's cases.
//   build/scaratune_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "scaratune/metrics.h"
#include "scaratune/simulator.h"

namespace {

using scaratune::ControllerParams;
using scaratune::ControllerType;

scaratune::ScenarioOptions Scenario(bool tracking) {
  scaratune::ScenarioOptions s;
  if (tracking) s.reference.type = scaratune::ReferenceType::kCosine;
  return s;
}

void Run(benchmark::State& state, ControllerType type, bool tracking, double rtol, bool metrics) {
  ControllerParams<double> controller;
  controller.type = type;
  const scaratune::ScenarioOptions scenario = Scenario(tracking);
  scaratune::SimulationOptions options;
  options.integrator.rtol = rtol;
  long steps = 0, rhs = 0;
  for (auto _ : state) {
    auto result = scaratune::Simulate<double>(scaratune::ModelType::kPaper, controller, scenario, options);
    if (metrics) {
      const scaratune::ClosedLoop<double> loop(scaratune::ModelType::kPaper, controller, scenario);
      benchmark::DoNotOptimize(scaratune::ComputeMetrics(loop, result, scaratune::MetricsOptions()));
    }
    steps = result.stats.accepted_steps;
    rhs = result.stats.rhs_evaluations;
    benchmark::DoNotOptimize(result);
  }
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["rhs"] = static_cast<double>(rhs);
  state.counters["sims_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_HybridStep(benchmark::State& s) { Run(s, ControllerType::kHybrid, false, 1e-6, false); }
void BM_HybridStepWithMetrics(benchmark::State& s) { Run(s, ControllerType::kHybrid, false, 1e-6, true); }
void BM_HybridStepRtol1e8(benchmark::State& s) { Run(s, ControllerType::kHybrid, false, 1e-8, false); }
void BM_PchStep(benchmark::State& s) { Run(s, ControllerType::kPch, false, 1e-6, false); }
void BM_BacksteppingStep(benchmark::State& s) { Run(s, ControllerType::kBackstepping, false, 1e-6, false); }
void BM_HybridTracking(benchmark::State& s) { Run(s, ControllerType::kHybrid, true, 1e-6, false); }

BENCHMARK(BM_HybridStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HybridStepWithMetrics)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HybridStepRtol1e8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PchStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BacksteppingStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HybridTracking)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
