// Robustness of a study's controllers over its uncertainty set: every
// controller on every scenario for every sample of the SampleSet, run as one
// batch (requests in sample-major order, executed in parallel, results in
// request order, so nothing depends on the number of threads).
//
// A sample whose values the spec rules reject is "rejected" for every run;
// a simulation that fails is "diverged" or "max_steps" (SolverStatus). The
// per-run statistics and sensitivities are computed by robustness_report.h.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/metrics.h"
#include "scaratune/spec.h"
#include "scaratune/uncertainty.h"

namespace scaratune {

struct SampleOutcome {
  std::string status = "ok";  // "ok", "rejected", "diverged", "max_steps"
  std::string message;        // why, if not ok
  std::optional<RunMetrics> metrics;
};

// One scenario × controller pair over every sample.
struct RobustnessRun {
  std::size_t scenario = 0;
  std::size_t controller = 0;
  std::vector<SampleOutcome> samples;  // indexed by sample
};

struct RobustnessOptions {
  int threads = 0;  // 0 = all cores
  // Called (serialised) after each finished simulation with (done, total).
  std::function<void(long, long)> progress;
};

struct RobustnessResult {
  std::vector<RobustnessRun> runs;  // scenario-major, as SimulateStudy
  long simulations = 0;
  double wall_time_s = 0.0;
};

// `study.uncertainty` must be set; `samples` = SampleSet(study).
RobustnessResult RunRobustness(const Study& study, const SampleSet& samples, const RobustnessOptions& options);

}  // namespace scaratune
