#include "scaratune/robustness.h"

#include <chrono>
#include <exception>

#include <omp.h>

#include "scaratune/runs.h"

namespace scaratune {

RobustnessResult RunRobustness(const Study& study, const SampleSet& samples, const RobustnessOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RobustnessResult out;
  const std::size_t n = samples.size();
  for (std::size_t s = 0; s < study.scenarios.size(); ++s) {
    for (std::size_t c = 0; c < study.controllers.size(); ++c) {
      RobustnessRun run;
      run.scenario = s;
      run.controller = c;
      run.samples.resize(n);
      out.runs.push_back(std::move(run));
    }
  }
  // Sample studies on the coordinator, in sample order.
  const nlohmann::json base = ResolvedJson(study);
  std::vector<std::optional<Study>> studies(n);
  for (std::size_t i = 0; i < n; ++i) {
    try {
      studies[i] = samples.SampleStudy(i, base, study.file);
    } catch (const SpecError& e) {
      for (RobustnessRun& run : out.runs) {
        run.samples[i].status = "rejected";
        run.samples[i].message = std::string("rejected sample: ") + e.what();
      }
    }
  }
  const long pairs = static_cast<long>(out.runs.size());
  const long total = static_cast<long>(n) * pairs;
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  long done = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long request = 0; request < total; ++request) {
    const std::size_t i = static_cast<std::size_t>(request / pairs);
    RobustnessRun& pair = out.runs[static_cast<std::size_t>(request % pairs)];
    SampleOutcome& outcome = pair.samples[i];
    if (studies[i]) {
      RunRecord record;
      record.scenario = pair.scenario;
      record.controller = pair.controller;
      SimulateRun(*studies[i], &record);  // never throws
      if (record.result.status != SolverStatus::kOk) {
        outcome.status = ToString(record.result.status);
        outcome.message = "at t = " + std::to_string(record.result.t_stop) + " s: " + record.result.message;
      }
      outcome.metrics = std::move(record.metrics);
    }
#pragma omp critical(scaratune_robustness_progress)
    {
      ++done;
      if (options.progress) {
        try {
          options.progress(done, total);
        } catch (const std::exception&) {  // never let an exception leave the parallel region
        }
      }
    }
  }
  out.simulations = total;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace scaratune
