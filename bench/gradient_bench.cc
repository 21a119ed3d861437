// What a cost-plus-gradient evaluation (GradientEvaluator::Evaluate, gradient.h)
// costs against one cost evaluation (Evaluator::Evaluate), the baseline,
// timed in alternation within each iteration so that a slow spell of a
// shared machine weighs on both alike. Cases: the project's Ceres tracking
// study (9 gains; ISE and control energy, cosine reference, friction and
// mismatch) and the hybrid unit step of evaluator_bench (12 gains, ITAE of
// the slower joint). Counters: CPU-time means of each, their ratio (issue
// 16's target: at most 3), and of the Jet simulation alone.
#include <benchmark/benchmark.h>

#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/search/gradient.h"

#include "bench_cases.h"

namespace {

using namespace scaratune;

double CpuMicroseconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

Study TrackingStudy() {
  const std::string file = std::string(SCARATUNE_SOURCE_DIR) + "/studies/tuning/hybrid_tracking_ceres.json";
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(file));
  doc["tuning"]["optimizer"] = {{"library", "nlopt"}, {"algorithm", "LD_LBFGS"}};
  doc["tuning"]["threads"] = 1;
  return ParseStudy(doc, file);
}

Study UnitStepStudy() {
  nlohmann::json doc = nlohmann::json::parse(bench::kHybridUnitStepTuning);
  doc["tuning"]["optimizer"] = {{"algorithm", "LD_LBFGS"}};
  return ParseStudy(doc, "bench_hybrid_unit_step.json");
}

void BM_CostAndGradient(benchmark::State& state, const Study& study) {
  const Evaluator evaluator(study);
  const GradientEvaluator gradient(evaluator);
  std::vector<double> values = evaluator.space().InitialValues();
  for (double& v : values) v *= 1.01;  // not the spec's own point
  const Study candidate = evaluator.CandidateStudy(values);
  using Jet12 = ceres::Jet<double, 12>;
  ControllerParams<Jet12> jet_gains = CastGains<Jet12>(candidate.controllers[0].params);
  jet_gains.T_C.v[0] = 1.0;
  double cost = 0.0, with_gradient = 0.0, jet_simulation = 0.0;
  for (auto _ : state) {
    const double t0 = CpuMicroseconds();
    benchmark::DoNotOptimize(evaluator.Evaluate(values, false));
    const double t1 = CpuMicroseconds();
    benchmark::DoNotOptimize(gradient.Evaluate(values));
    const double t2 = CpuMicroseconds();
    benchmark::DoNotOptimize(
        Simulate<Jet12>(candidate.controller_model, jet_gains, candidate.scenarios[0], candidate.simulation));
    cost += t1 - t0;
    with_gradient += t2 - t1;
    jet_simulation += CpuMicroseconds() - t2;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["cost_us"] = cost / n;
  state.counters["gradient_us"] = with_gradient / n;
  state.counters["gradient_over_cost"] = with_gradient / cost;
  state.counters["jet12_simulation_over_cost"] = jet_simulation / cost;
}

const Study kTracking = TrackingStudy();
const Study kUnitStep = UnitStepStudy();
BENCHMARK_CAPTURE(BM_CostAndGradient, tracking_ceres_study, kTracking)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CostAndGradient, hybrid_unit_step, kUnitStep)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
