// The runs of tuning candidates: a candidate's parameter values written into
// the resolved study at their JSON pointers, the result checked by the spec's
// rules, then one scenario × controller simulated with the metrics the cost
// needs. A pure function of (values, request), so any thread or process
// gives the same record; Describe() carries it to other processes.
//
// When every parameter points into controllers (the usual gains and T_C),
// only those controllers are read again (ParseController, by the same rules
// as ParseStudy); otherwise the whole candidate document is parsed.
//
// A request with a sample index i ≥ 0 runs the candidate on uncertainty
// sample i (uncertainty.h): the candidate's values, then the sample's, in the
// resolved document. The N sampled studies are read once, when the task is
// made, so a sample run costs what a nominal one does. A candidate the rules
// reject is a rejection as for a nominal run; a sample whose values they
// reject (with the candidate's accepted) is a rejection with sample_rejected.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/executor.h"
#include "scaratune/metrics/metrics.h"
#include "scaratune/study/spec.h"
#include "scaratune/study/tuning_options.h"
#include "scaratune/uncertainty/uncertainty.h"

namespace scaratune {

class CandidateTask : public RunTask {
 public:
  // `resolved`: ResolvedJson of the study; `file` names it in messages;
  // `uncertainty`: the study's uncertainty block, if requests name samples.
  CandidateTask(nlohmann::json resolved, std::vector<ParameterOptions> parameters, MetricSet metrics,
                std::string file, std::optional<UncertaintyOptions> uncertainty = std::nullopt);
  // The same task with other metrics (sharing the sampled studies).
  CandidateTask(const CandidateTask& other, MetricSet metrics);
  // From Describe() of another process's task (throws on a malformed one).
  static std::unique_ptr<CandidateTask> FromDescription(const nlohmann::json& description);

  void Run(const std::vector<double>& values, const RunRequest& request, RunRecord* out) const override;
  nlohmann::json Describe() const override;

  // The whole study a candidate describes (throws SpecError if the rules reject it).
  Study CandidateStudy(const std::vector<double>& values) const;
  // What a run needs of it: no source, tuning or pareto blocks.
  Study RunStudy(const std::vector<double>& values) const;
  const MetricSet& metrics() const { return metrics_; }

 private:
  // Per tuned controller: its resolved document and (parameter index,
  // pointer below the controller) of each parameter in it.
  struct TunedController {
    std::size_t index = 0;
    nlohmann::json resolved;
    std::vector<std::pair<std::size_t, nlohmann::json::json_pointer>> parameters;
  };
  // Copies of each tuned controller's document, reused across runs: a
  // candidate writes every parameter, so a used copy reads as a fresh one
  // once written, and copying a document costs as much as reading it.
  struct ScratchDocuments {
    std::mutex mutex;
    std::vector<std::vector<std::unique_ptr<nlohmann::json>>> free;  // per tuned controller
  };

  // Sample i's study with the spec's gains, or why the rules reject it.
  struct SampledStudies {
    std::vector<std::optional<Study>> studies;
    std::vector<std::string> rejections;
  };

  // The resolved document with the candidate's values written in.
  nlohmann::json CandidateDocument(const std::vector<double>& values) const;
  // Writes the candidate's tuned controllers (tuned_controllers_ set) into `controllers`.
  void SetTunedControllers(const std::vector<double>& values, std::vector<ControllerSpec>* controllers) const;
  // Candidate `values` on sample i; sets out->rejection if the rules reject either.
  bool SampleRunStudy(const std::vector<double>& values, std::size_t i, Study* study, RunRecord* out) const;

  nlohmann::json resolved_;
  std::vector<ParameterOptions> parameters_;
  MetricSet metrics_;
  std::string file_;
  Study base_;  // the resolved study, for the runs
  std::optional<std::vector<TunedController>> tuned_controllers_;  // set if every parameter is a gain
  std::shared_ptr<ScratchDocuments> scratch_ = std::make_shared<ScratchDocuments>();
  std::optional<UncertaintyOptions> uncertainty_;
  std::shared_ptr<const SampleSet> samples_;          // set with uncertainty_
  std::shared_ptr<const SampledStudies> sampled_;      // set with uncertainty_
};

}  // namespace scaratune
