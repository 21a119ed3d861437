// Robustness of a study's controllers over its uncertainty set: every
// controller on every scenario for every sample of the SampleSet, as run
// requests (sample-major order) to a RunExecutor (executor.h: threads, or the
// ranks of an MPI job), results in request order, so nothing depends on the
// number of threads or ranks.
//
// A sample whose values the spec rules reject is "rejected" for every run;
// a simulation that fails is "diverged" or "max_steps" (SolverStatus). The
// per-run statistics and sensitivities are computed by robustness_report.h.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scaratune/evaluation/executor.h"
#include "scaratune/metrics/metrics.h"
#include "scaratune/study/spec.h"
#include "scaratune/uncertainty/uncertainty.h"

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
  int threads = 0;  // 0 = all cores; used when executor is null
  std::shared_ptr<const RunExecutor> executor;  // null: ThreadExecutor(threads)
  // Called after each batch of samples with (simulations done, total).
  std::function<void(long, long)> progress;

  // *field "threads" (at least 0); *error as every IsValid of the library's.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct RobustnessResult {
  std::vector<RobustnessRun> runs;  // scenario-major, as SimulateStudy
  long simulations = 0;
  double wall_time_s = 0.0;
};

// The runs of one study's uncertainty samples: request.sample is the sample
// index (the candidate values are unused: the study's own gains run). A
// sample the spec rules reject comes back as a rejection.
class SampleTask : public RunTask {
 public:
  // `study.uncertainty` must be set; `samples` = SampleSet(study).
  SampleTask(const Study& study, const SampleSet& samples);
  static std::unique_ptr<SampleTask> FromDescription(const nlohmann::json& description);

  void Run(const std::vector<double>& values, const RunRequest& request, RunRecord* out) const override;
  nlohmann::json Describe() const override;

 private:
  Study study_;
  SampleSet samples_;
  nlohmann::json base_;  // ResolvedJson(study_)
};

// `study.uncertainty` must be set; `samples` = SampleSet(study). Throws
// std::invalid_argument for options that fail their IsValid and SpecError for
// a study without an uncertainty block or one that breaks a rule (CheckStudy).
RobustnessResult RunRobustness(const Study& study, const SampleSet& samples, const RobustnessOptions& options);

}  // namespace scaratune
