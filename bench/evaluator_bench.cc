// What an Evaluator spends on one candidate besides integrating, on the
// hybrid unit step (one scenario, rtol 1e-6, objective ITAE of the slower
// joint, 12 tuned gains): the parts timed one by one, beside the whole
// Evaluate, in the same run. The summary prints each part as a fraction of
// the integration (BM_EvalPart/simulate), the baseline; BM_OverheadInterleaved
// gives the overhead with both timed in alternation. BM_CandidateSpread
// measures the spread of candidate costs over a population study's space.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/evaluation/runs.h"

#include "bench_cases.h"

namespace {

using namespace scaratune;

const Study& UnitStepStudy() {
  static const Study study =
      ParseStudy(nlohmann::json::parse(bench::kHybridUnitStepTuning), "bench_hybrid_unit_step.json");
  return study;
}

std::map<std::string, double>& Medians() {
  static std::map<std::string, double> m;
  return m;
}

// The spec's own candidate with every gain 1 % up: not the cached default.
std::vector<double> Candidate(const Evaluator& evaluator) {
  std::vector<double> v = evaluator.space().InitialValues();
  for (double& x : v) x *= 1.01;
  return v;
}

void BM_EvalPart(benchmark::State& state, const std::string& part) {
  const Study& study = UnitStepStudy();
  const Evaluator evaluator(study);
  const std::vector<double> values = Candidate(evaluator);
  const Study candidate = evaluator.CandidateStudy(values);
  const ScenarioOptions& scenario = candidate.scenarios[0];
  const ControllerParams<double>& controller = candidate.controllers[0].params;
  const SimulationResult<double> run =
      Simulate<double>(candidate.controller_model, controller, scenario, candidate.simulation);
  const ClosedLoop<double> loop(candidate.controller_model, controller, scenario);
  const MetricSet needed = evaluator.needed_metrics();
  for (auto _ : state) {
    if (part == "simulate") {
      benchmark::DoNotOptimize(Simulate<double>(candidate.controller_model, controller, scenario, candidate.simulation));
    } else if (part == "candidate_study") {
      benchmark::DoNotOptimize(evaluator.CandidateStudy(values));
    } else if (part == "run_study") {
      benchmark::DoNotOptimize(evaluator.task().RunStudy(values));
    } else if (part == "metrics_all") {
      benchmark::DoNotOptimize(ComputeMetrics(loop, run, candidate.metrics));
    } else if (part == "metrics_needed") {
      benchmark::DoNotOptimize(ComputeMetrics(loop, run, candidate.metrics, needed));
    } else if (part == "evaluate") {
      benchmark::DoNotOptimize(evaluator.Evaluate(values));
    }
  }
}

// The overhead target's own measurement: Evaluate and the bare integration
// alternate within each iteration, so a slow spell of a shared machine
// weighs on both alike. Counters: CPU-time means of each, and the overhead
// (evaluate − simulate) as a fraction of the integration.
void BM_OverheadInterleaved(benchmark::State& state) {
  const Study& study = UnitStepStudy();
  const Evaluator evaluator(study);
  const std::vector<double> values = Candidate(evaluator);
  const Study candidate = evaluator.CandidateStudy(values);
  const auto cpu_us = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
  };
  double simulate = 0.0, evaluate = 0.0;
  for (auto _ : state) {
    const double t0 = cpu_us();
    benchmark::DoNotOptimize(Simulate<double>(candidate.controller_model, candidate.controllers[0].params,
                                              candidate.scenarios[0], candidate.simulation));
    const double t1 = cpu_us();
    benchmark::DoNotOptimize(evaluator.Evaluate(values));
    simulate += t1 - t0;
    evaluate += cpu_us() - t1;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["simulate_us"] = simulate / n;
  state.counters["evaluate_us"] = evaluate / n;
  state.counters["overhead"] = (evaluate - simulate) / simulate;
}

// Per-candidate compute time and its spread, the inputs of the scaling model
// (docs/how-to/cluster.md): 64 candidates drawn uniformly in the unit
// cube of bench/mpi_pop64.json's space, each evaluated alone on one thread;
// counters: mean, coefficient of variation, min and max of the per-candidate
// wall times.
void BM_CandidateSpread(benchmark::State& state) {
  static const Study study = LoadStudy(SCARATUNE_SOURCE_DIR "/bench/mpi_pop64.json");
  static const Evaluator evaluator(study, std::make_shared<SerialExecutor>());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<std::vector<double>> candidates(64);
  for (std::vector<double>& c : candidates) {
    std::vector<double> unit(evaluator.space().size());
    for (double& u : unit) u = uniform(rng);
    c = evaluator.space().Values(unit);
  }
  std::vector<double> ms(candidates.size(), 0.0);
  for (auto _ : state) {
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(evaluator.Evaluate(candidates[i], /*parallel_runs=*/false));
      ms[i] += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
  }
  double mean = 0.0, var = 0.0;
  for (double& m : ms) mean += (m /= static_cast<double>(state.iterations())) / static_cast<double>(ms.size());
  for (double m : ms) var += (m - mean) * (m - mean) / static_cast<double>(ms.size() - 1);
  state.counters["mean_ms"] = mean;
  state.counters["cv"] = std::sqrt(var) / mean;
  state.counters["min_ms"] = *std::min_element(ms.begin(), ms.end());
  state.counters["max_ms"] = *std::max_element(ms.begin(), ms.end());
}

// Keeps the median (or the only) time per benchmark for the summary.
class Summary : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type == Run::RT_Aggregate && !median) continue;
      const std::string name = r.run_name.str();
      if (median || !Medians().count(name)) {
        Medians()[name] = r.GetAdjustedCPUTime();
        const auto overhead = r.counters.find("overhead");
        if (overhead != r.counters.end()) Medians()[name + ":overhead"] = overhead->second;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

void PrintSummary() {
  const auto& m = Medians();
  const auto find = [&](const char* part) {
    const auto it = m.find(std::string("BM_EvalPart/") + part);
    return it == m.end() ? 0.0 : it->second;
  };
  const double simulate = find("simulate");
  if (simulate > 0.0) {
    std::printf("\nPer candidate, hybrid unit step, objective ITAE (CPU time / integration CPU time; single-threaded;\n"
                "each part timed on its own, so a shared machine's drift between parts shows here):\n\n");
    std::printf("| part | time [us] | / integration |\n|---|---|---|\n");
    for (const char* part : {"simulate", "run_study", "candidate_study", "metrics_all", "metrics_needed", "evaluate"}) {
      std::printf("| %s | %.1f | %.3f |\n", part, find(part), find(part) / simulate);
    }
    std::printf("| evaluate - simulate | %.1f | %.3f |\n", find("evaluate") - simulate,
                (find("evaluate") - simulate) / simulate);
  }
  const auto interleaved = m.find("BM_OverheadInterleaved:overhead");
  if (interleaved != m.end()) {
    std::printf("\nThe overhead, Evaluate and the integration timed in alternation: (evaluate - simulate) / simulate = %.3f\n",
                interleaved->second);
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_EvalPart, simulate, std::string("simulate"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvalPart, candidate_study, std::string("candidate_study"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvalPart, run_study, std::string("run_study"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvalPart, metrics_all, std::string("metrics_all"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvalPart, metrics_needed, std::string("metrics_needed"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvalPart, evaluate, std::string("evaluate"))->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OverheadInterleaved)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CandidateSpread)->UseRealTime()->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Summary reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  PrintSummary();
  benchmark::Shutdown();
  return 0;
}
