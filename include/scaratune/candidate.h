// The runs of tuning candidates: a candidate's parameter values written into
// the resolved study at their JSON pointers, the result checked by the spec's
// rules, then one scenario × controller simulated with the metrics the cost
// needs. A pure function of (values, request), so any thread or process
// gives the same record; Describe() carries it to other processes.
//
// When every parameter points into controllers (the usual gains and T_C),
// only those controllers are read again (ParseController, by the same rules
// as ParseStudy); otherwise the whole candidate document is parsed.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/executor.h"
#include "scaratune/metrics.h"
#include "scaratune/spec.h"
#include "scaratune/tuning_options.h"

namespace scaratune {

class CandidateTask : public RunTask {
 public:
  // `resolved`: ResolvedJson of the study; `file` names it in messages.
  CandidateTask(nlohmann::json resolved, std::vector<ParameterOptions> parameters, MetricSet metrics,
                std::string file);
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

  nlohmann::json resolved_;
  std::vector<ParameterOptions> parameters_;
  MetricSet metrics_;
  std::string file_;
  Study base_;  // the resolved study, for the runs
  std::optional<std::vector<TunedController>> tuned_controllers_;  // set if every parameter is a gain
};

}  // namespace scaratune
