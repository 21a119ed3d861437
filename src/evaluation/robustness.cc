#include "scaratune/evaluation/robustness.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>

#include "core/options_check.h"
#include "scaratune/evaluation/runs.h"

namespace scaratune {

SampleTask::SampleTask(const Study& study, const SampleSet& samples)
    : study_(study), samples_(samples), base_(ResolvedJson(study)) {}

namespace {
// RebuildRunTask's factory for {"kind": "sample"} (executor.h).
const RunTaskKind kSampleTaskKind("sample", [](const nlohmann::json& d) -> std::unique_ptr<RunTask> {
  return SampleTask::FromDescription(d);
});
}  // namespace

std::unique_ptr<SampleTask> SampleTask::FromDescription(const nlohmann::json& d) {
  Study study = ParseStudy(d.at("source"), d.at("file").get<std::string>());
  if (!study.uncertainty) throw std::invalid_argument("sample task: the study has no uncertainty block");
  study.uncertainty->samples = d.at("samples").get<long>();
  const SampleSet samples(study);
  return std::make_unique<SampleTask>(study, samples);
}

nlohmann::json SampleTask::Describe() const {
  // The samples are drawn from the study's seed: the same on every process.
  return {{"kind", "sample"}, {"source", study_.source}, {"file", study_.file},
          {"samples", study_.uncertainty->samples}};
}

void SampleTask::Run(const std::vector<double>&, const RunRequest& request, RunRecord* out) const {
  Study sampled;
  try {
    sampled = samples_.SampleStudy(static_cast<std::size_t>(request.sample), base_, study_.file);
  } catch (const SpecError& e) {
    out->rejection = e.what();
    return;
  }
  SimulateRun(sampled, out);
}

bool RobustnessOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (threads < 0) return check.FailInteger("threads", "threads must be >= 0 (0: all cores)", threads);
  return true;
}

RobustnessResult RunRobustness(const Study& study, const SampleSet& samples, const RobustnessOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("RunRobustness: robustness options: " + error);
  if (!study.uncertainty) throw SpecError(study.file, "/uncertainty", "missing; robustness needs an \"uncertainty\" block");
  CheckStudy(study);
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
  const std::shared_ptr<const RunExecutor> executor =
      options.executor ? options.executor : std::make_shared<ThreadExecutor>(options.threads);
  const SampleTask task(study, samples);
  const std::vector<std::vector<double>> no_values(1);
  const long pairs = static_cast<long>(out.runs.size());
  const long total = static_cast<long>(n) * pairs;
  // Batches of whole samples, large enough that the workers' idle tail at a
  // batch's end is small, small enough for progress along the way.
  const std::size_t per_batch = std::max<std::size_t>(64, 16 * static_cast<std::size_t>(executor->Workers()));
  std::vector<RunRequest> requests;
  std::vector<RunRecord> records;
  long done = 0;
  for (std::size_t first = 0; first < n; first += per_batch) {
    const std::size_t last = std::min(n, first + per_batch);
    requests.clear();
    for (std::size_t i = first; i < last; ++i) {
      for (const RobustnessRun& pair : out.runs) requests.push_back({0, pair.scenario, pair.controller, static_cast<long>(i)});
    }
    executor->Execute(task, no_values, requests, &records);
    for (std::size_t k = 0; k < requests.size(); ++k) {
      SampleOutcome& outcome = out.runs[k % out.runs.size()].samples[static_cast<std::size_t>(requests[k].sample)];
      RunRecord& record = records[k];
      if (!record.rejection.empty()) {
        outcome.status = "rejected";
        outcome.message = "rejected sample: " + record.rejection;
      } else if (record.result.status != SolverStatus::kOk) {
        outcome.status = ToString(record.result.status);
        outcome.message = "at t = " + std::to_string(record.result.t_stop) + " s: " + record.result.message;
      }
      outcome.metrics = std::move(record.metrics);
    }
    done += static_cast<long>(requests.size());
    if (options.progress) options.progress(done, total);
  }
  out.simulations = total;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace scaratune
