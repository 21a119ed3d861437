// Cost of closed-loop simulations of the paper's cases, ours (Radau IIA 5)
// beside SUNDIALS CVODE (BDF, dense direct solver) on the same right-hand
// side, tolerances and breakpoints, in one run:
//   build/scaratune_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Counters per simulation: sims_per_s, accepted and rejected steps, rhs
// (right-hand-side evaluations, CVODE's difference-quotient Jacobian
// included), jac, lu, q_err (max |q − q_ref| in rad on a dense grid) and
// metric_score (max over every metric of |m − m_ref| / (1e-6 |m_ref| + floor):
// ≤ 1 means every metric within 1e-6 relative of the tight reference, or
// within the floor where its true value is ~0; see bench_cases.h). After the
// runs a summary table prints the medians and the ratios ours / CVODE, the Jet
// cost and the parallel speed-ups.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <ceres/jet.h>

#include "bench_cases.h"
#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/study/spec.h"
#ifdef SCARATUNE_HAVE_CVODE
#include "cvode_integrator.h"
#endif

namespace {

using namespace scaratune;
using namespace scaratune::bench;
using Jet12 = ceres::Jet<double, 12>;

double AtolFor(double rtol) { return 1e-3 * rtol; }  // (1e-6, 1e-9) and (1e-8, 1e-11)

// One tight reference per case, computed once.
const SimulationResult<double>& CachedReference(const Case& c) {
  static std::map<std::string, std::unique_ptr<SimulationResult<double>>> cache;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[c.name];
  if (!slot) slot = std::make_unique<SimulationResult<double>>(Reference(c));
  return *slot;
}

void SetCounters(benchmark::State& state, const SimulationResult<double>& r, const Accuracy& a) {
  state.counters["sims_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["accepted"] = static_cast<double>(r.stats.accepted_steps);
  state.counters["rejected"] = static_cast<double>(r.stats.rejected_steps);
  state.counters["rhs"] = static_cast<double>(r.stats.rhs_evaluations);
  state.counters["jac"] = static_cast<double>(r.stats.jacobian_evaluations);
  state.counters["lu"] = static_cast<double>(r.stats.lu_decompositions);
  state.counters["q_err"] = a.q_error;
  state.counters["metric_score"] = a.metric_error + 1e6 * a.null_mismatches;
  state.counters["metric_rel"] = a.max_relative;
  if (r.status != SolverStatus::kOk) state.SkipWithError(r.message.c_str());
}

void BM_Radau(benchmark::State& state, const std::string& name, double rtol) {
  const Case& c = FindCase(name);
  const SimulationOptions o = Options(c, rtol, AtolFor(rtol));
  SimulationResult<double> r;
  for (auto _ : state) {
    r = Simulate<double>(ModelType::kPaper, c.controller, c.scenario, o);
    benchmark::DoNotOptimize(r);
  }
  SetCounters(state, r, Compare(c, r, CachedReference(c)));
}

#ifdef SCARATUNE_HAVE_CVODE
void BM_Cvode(benchmark::State& state, const std::string& name, double rtol) {
  const Case& c = FindCase(name);
  const SimulationOptions o = Options(c, rtol, AtolFor(rtol));
  CvodeIntegrator integrator(o.integrator, /*record_dense=*/false);
  SimulationResult<double> r;
  for (auto _ : state) {
    r = SimulateCvode(ModelType::kPaper, c.controller, c.scenario, o, integrator);
    benchmark::DoNotOptimize(r);
  }
  // Accuracy from a second run that records CVODE's dense output (cubic pieces,
  // four per step, through CVODE's own interpolant), outside the timing.
  CvodeIntegrator recorder(o.integrator, /*record_dense=*/true);
  const SimulationResult<double> dense = SimulateCvode(ModelType::kPaper, c.controller, c.scenario, o, recorder);
  SetCounters(state, r, Compare(c, dense, CachedReference(c)));
}
#endif

// Jets for all tuned parameters: BS k1, k2 (4), PCH KP, KD, a (7), T_C.
ControllerParams<Jet12> Lift(const ControllerParams<double>& c) {
  ControllerParams<Jet12> j = CastGains<Jet12>(c);
  for (int k = 0; k < 2; ++k) {
    j.backstepping.k1(k).v(k) = 1.0;
    j.backstepping.k2(k).v(2 + k) = 1.0;
    j.pch.KP(k).v(4 + k) = 1.0;
    j.pch.KD(k).v(6 + k) = 1.0;
  }
  for (int k = 0; k < 3; ++k) j.pch.a(k).v(8 + k) = 1.0;
  j.T_C.v(11) = 1.0;
  return j;
}

void BM_Jet(benchmark::State& state, const std::string& name) {
  const Case& c = FindCase(name);
  const SimulationOptions o = Options(c, 1e-6, AtolFor(1e-6));
  const ControllerParams<Jet12> lifted = Lift(c.controller);
  SimulationResult<Jet12> r;
  for (auto _ : state) {
    r = Simulate<Jet12>(ModelType::kPaper, lifted, c.scenario, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["sims_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["accepted"] = static_cast<double>(r.stats.accepted_steps);
  state.counters["rhs"] = static_cast<double>(r.stats.rhs_evaluations);
}

// 256 candidates of a tuning study: the hybrid step with T_C and k1 varied.
std::vector<ControllerParams<double>> Candidates() {
  std::vector<ControllerParams<double>> out;
  for (int i = 0; i < 256; ++i) {
    ControllerParams<double> c;
    c.T_C = 0.05 + 0.55 * (i % 16) / 15.0;
    c.backstepping.k1 << 500.0 + 50.0 * (i / 16), 500.0 + 50.0 * (i / 16);
    out.push_back(c);
  }
  return out;
}

void BM_Batch256(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  static const std::vector<ControllerParams<double>> candidates = Candidates();
  const ScenarioOptions scenario;
  const SimulationOptions o = Options(FindCase("hybrid_step"), 1e-6, 1e-9);
  for (auto _ : state) {
    long steps = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 4) reduction(+ : steps)
    for (int i = 0; i < 256; ++i) {
      steps += Simulate<double>(ModelType::kPaper, candidates[i], scenario, o).stats.accepted_steps;
    }
    benchmark::DoNotOptimize(steps);
  }
  state.counters["sims_per_s"] =
      benchmark::Counter(256.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// One pagmo generation: 64 candidates of the hybrid unit step tuning study
// (paper gains, rtol 1e-6, objective ITAE; T_C and k1 varied) through
// Evaluator::EvaluateBatch, as the pagmo backend hands it a generation.
void BM_Generation64(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  static const scaratune::Study study = scaratune::ParseStudy(nlohmann::json::parse(R"({
      "name": "hybrid_step_generation",
      "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
      "controllers": [{"name": "hybrid", "type": "hybrid"}],
      "tuning": {"parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1.0},
                                {"path": "/controllers/0/backstepping/k1/0", "lower": 100, "upper": 5000, "scale": "log"},
                                {"path": "/controllers/0/backstepping/k1/1", "lower": 100, "upper": 5000, "scale": "log"}],
                 "objective": [{"metric": "itae", "joint": "sum"}]}})"), "bench");
  const scaratune::Evaluator evaluator(study, std::make_shared<scaratune::ThreadExecutor>(threads));
  std::vector<std::vector<double>> batch;
  for (int i = 0; i < 64; ++i) {
    batch.push_back({0.05 + 0.55 * (i % 8) / 7.0, 500.0 + 100.0 * (i / 8), 500.0 + 100.0 * (i / 8)});
  }
  for (auto _ : state) {
    std::vector<scaratune::CostResult> r = evaluator.EvaluateBatch(batch);
    benchmark::DoNotOptimize(r);
  }
  state.counters["candidates_per_s"] =
      benchmark::Counter(64.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// A trivially parallel arithmetic loop on the same threads: 256 independent
// chunks of dependent floating-point operations, no memory traffic.
void BM_TrivialLoop(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    double total = 0.0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 4) reduction(+ : total)
    for (int i = 0; i < 256; ++i) {
      double x = 1.0 + 1e-3 * i, y = 0.5;
      for (int k = 0; k < 100000; ++k) {
        x = x * 0.9999999 + 1e-7;
        y = y * 1.0000001 - 1e-8 * x;
      }
      total += x + y;
    }
    benchmark::DoNotOptimize(total);
  }
}

// Cost against the horizon (hybrid step and tracking at rtol 1e-6).
void BM_Horizon(benchmark::State& state, const std::string& name) {
  Case c = FindCase(name);
  c.duration = static_cast<double>(state.range(0));
  const SimulationOptions o = Options(c, 1e-6, 1e-9);
  SimulationResult<double> r;
  for (auto _ : state) {
    r = Simulate<double>(ModelType::kPaper, c.controller, c.scenario, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["accepted"] = static_cast<double>(r.stats.accepted_steps);
}

// Cost of one objective over n scenarios (steps to n different targets,
// every metric computed), run one after the other.
void BM_Scenarios(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<ScenarioOptions> scenarios(n);
  for (int i = 0; i < n; ++i) {
    scenarios[i].reference.target = {1.0 - 0.1 * i, 0.5 + 0.1 * i};
  }
  const ControllerParams<double> controller;
  const SimulationOptions o = Options(FindCase("hybrid_step"), 1e-6, 1e-9);
  for (auto _ : state) {
    double sum = 0.0;
    for (const ScenarioOptions& s : scenarios) {
      const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, controller, s, o);
      const ClosedLoop<double> loop(ModelType::kPaper, controller, s);
      sum += ComputeMetrics(loop, r, MetricsOptions()).joints[0].iae;
    }
    benchmark::DoNotOptimize(sum);
  }
}

// Keeps the median (or the only) real time per benchmark name for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  struct Row {
    double ms = 0.0;
    std::map<std::string, double> counters;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Aggregate && !median) continue;
      std::string name = run.run_name.str();
      Row row;
      row.ms = run.GetAdjustedRealTime() * (run.time_unit == benchmark::kMicrosecond ? 1e-3 : 1.0);
      if (run.time_unit == benchmark::kNanosecond) row.ms *= 1e-6;
      for (const auto& [k, v] : run.counters) row.counters[k] = v.value;
      if (median || rows_.find(name) == rows_.end()) rows_[name] = row;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  const Row* Find(const std::string& name) const {
    auto it = rows_.find(name);
    return it == rows_.end() ? nullptr : &it->second;
  }

 private:
  std::map<std::string, Row> rows_;
};

std::string Key(const std::string& solver, const std::string& c, const char* rtol) {
  return "BM_" + solver + "/" + c + "/rtol:" + rtol;
}

void PrintSummary(const SummaryReporter& rep) {
  std::printf("\nSummary (medians of the repetitions; time per simulation):\n\n");
  std::printf("| case | rtol | ours [ms] | CVODE [ms] | ours/CVODE | steps ours / CVODE | rhs ours / CVODE | "
              "q error ours / CVODE [rad] | metric score ours / CVODE | max rel. metric error ours / CVODE |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : Cases()) {
    for (const char* rtol : {"1e-6", "1e-8"}) {
      const SummaryReporter::Row* a = rep.Find(Key("Radau", c.name, rtol));
      const SummaryReporter::Row* b = rep.Find(Key("Cvode", c.name, rtol));
      if (!a) continue;
      auto cnt = [](const SummaryReporter::Row* r, const char* k) { return r ? r->counters.at(k) : 0.0; };
      if (b) {
        std::printf("| %s | %s | %.3f | %.3f | %.2f | %.0f (+%.0f) / %.0f (+%.0f) | %.0f / %.0f | %.1e / %.1e | %.2g / %.2g | %.1e / %.1e |\n",
                    c.name.c_str(), rtol, a->ms, b->ms, a->ms / b->ms, cnt(a, "accepted"), cnt(a, "rejected"),
                    cnt(b, "accepted"), cnt(b, "rejected"), cnt(a, "rhs"), cnt(b, "rhs"), cnt(a, "q_err"),
                    cnt(b, "q_err"), cnt(a, "metric_score"), cnt(b, "metric_score"), cnt(a, "metric_rel"),
                    cnt(b, "metric_rel"));
      } else {
        std::printf("| %s | %s | %.3f | — | — | %.0f (+%.0f) | %.0f | %.1e | %.2g |\n", c.name.c_str(), rtol, a->ms,
                    cnt(a, "accepted"), cnt(a, "rejected"), cnt(a, "rhs"), cnt(a, "q_err"), cnt(a, "metric_score"));
      }
    }
  }
  std::printf("\n| Jet<double, 12> (12 tuned parameters), rtol 1e-6 | Jet [ms] | double [ms] | Jet / double |\n|---|---|---|---|\n");
  for (const Case& c : Cases()) {
    const SummaryReporter::Row* j = rep.Find("BM_Jet/" + c.name);
    const SummaryReporter::Row* d = rep.Find(Key("Radau", c.name, "1e-6"));
    if (j && d) std::printf("| %s | %.3f | %.3f | %.2f |\n", c.name.c_str(), j->ms, d->ms, j->ms / d->ms);
  }
  const auto* b1 = rep.Find("BM_Batch256/threads:1/real_time");
  const auto* b2 = rep.Find("BM_Batch256/threads:2/real_time");
  const auto* l1 = rep.Find("BM_TrivialLoop/threads:1/real_time");
  const auto* l2 = rep.Find("BM_TrivialLoop/threads:2/real_time");
  if (b1 && b2 && l1 && l2) {
    const double sb = b1->ms / b2->ms, sl = l1->ms / l2->ms;
    std::printf("\n| 256 simulations | 1 thread [ms] | 2 threads [ms] | speed-up |\n|---|---|---|---|\n");
    std::printf("| hybrid step batch | %.1f | %.1f | %.2f |\n", b1->ms, b2->ms, sb);
    std::printf("| trivial FP loop | %.1f | %.1f | %.2f |\n", l1->ms, l2->ms, sl);
    std::printf("| batch speed-up / trivial speed-up | | | %.2f |\n", sb / sl);
  }
  const auto* g1 = rep.Find("BM_Generation64/threads:1/real_time");
  const auto* g2 = rep.Find("BM_Generation64/threads:2/real_time");
  if (g1 && g2 && l1 && l2) {
    const double sg = g1->ms / g2->ms, sl = l1->ms / l2->ms;
    std::printf("\n| one generation, 64 candidates (EvaluateBatch) | 1 thread [ms] | 2 threads [ms] | speed-up |\n"
                "|---|---|---|---|\n");
    std::printf("| hybrid unit step, ITAE | %.1f | %.1f | %.2f |\n", g1->ms, g2->ms, sg);
    std::printf("| trivial FP loop | %.1f | %.1f | %.2f |\n", l1->ms, l2->ms, sl);
    std::printf("| generation speed-up / trivial speed-up | | | %.2f |\n", sg / sl);
  }
  std::printf("\n| horizon [s] | hybrid step [ms] (steps) | hybrid tracking [ms] (steps) |\n|---|---|---|\n");
  for (int h : {1, 2, 4, 8}) {
    const auto* s = rep.Find("BM_Horizon/hybrid_step/" + std::to_string(h));
    const auto* t = rep.Find("BM_Horizon/hybrid_tracking/" + std::to_string(h));
    if (s && t) {
      std::printf("| %d | %.3f (%.0f) | %.3f (%.0f) |\n", h, s->ms, s->counters.at("accepted"), t->ms,
                  t->counters.at("accepted"));
    }
  }
  std::printf("\n| scenarios in one objective | time [ms] | per scenario [ms] |\n|---|---|---|\n");
  for (int n : {1, 2, 4, 8}) {
    const auto* s = rep.Find("BM_Scenarios/" + std::to_string(n));
    if (s) std::printf("| %d | %.3f | %.3f |\n", n, s->ms, s->ms / n);
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (const Case& c : Cases()) {
    for (const auto& [label, rtol] : {std::pair<const char*, double>{"1e-6", 1e-6}, {"1e-8", 1e-8}}) {
      benchmark::RegisterBenchmark(Key("Radau", c.name, label).c_str(), BM_Radau, c.name, rtol)
          ->Unit(benchmark::kMillisecond);
#ifdef SCARATUNE_HAVE_CVODE
      benchmark::RegisterBenchmark(Key("Cvode", c.name, label).c_str(), BM_Cvode, c.name, rtol)
          ->Unit(benchmark::kMillisecond);
#endif
    }
  }
  for (const Case& c : Cases()) {
    benchmark::RegisterBenchmark(("BM_Jet/" + c.name).c_str(), BM_Jet, c.name)->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_Batch256", BM_Batch256)
      ->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Generation64", BM_Generation64)
      ->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_TrivialLoop", BM_TrivialLoop)
      ->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
  for (const char* name : {"hybrid_step", "hybrid_tracking"}) {
    benchmark::RegisterBenchmark((std::string("BM_Horizon/") + name).c_str(), BM_Horizon, std::string(name))
        ->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_Scenarios", BM_Scenarios)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  PrintSummary(reporter);
  benchmark::Shutdown();
  return 0;
}
