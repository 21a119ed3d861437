// From a candidate parameter vector to a cost: the Evaluator writes the values
// into the resolved study, re-reads it (so every validation rule applies),
// simulates the runs the objective and constraints need and reduces their
// metrics. It is a pure function of the study and the candidate, so batches
// may be evaluated in any order or in parallel with identical results.
//
// Cost = Σ_terms weight · value / scale, where a term's value is its metric
// reduced over joints (joint 1, 2, max or sum) and aggregated over its
// scenarios (mean or worst). A null metric (never settles, never recovers)
// takes the term's penalty (default 2·duration for time metrics). A
// candidate whose simulation fails or that the spec rules reject (Md not
// positive definite, ...) costs `failure_cost` and is infeasible.
// Constraint i gives g_i = (value − max)/scale or (min − value)/scale;
// feasible means every g_i ≤ 0.
//
// A term "over": "uncertainty" has its value on each of the N samples of the
// study's uncertainty set (its runs with RunRequest::sample = 0..N−1), reduced
// by its statistic (statistics.h): mean, worst, Q(q), CVaR_q. A sample fails
// if a run of any uncertainty term fails in it (a simulation failure, a
// sample the rules reject) or gives such a term a non-finite value;
// failure_rate is the fraction of failed samples (its own scenarios and
// controller only add runs that must not fail). Failed samples are tolerated
// only where the study says how many: if the tuning block has a failure_rate
// term, the failed samples are left out of every other term's statistic (as
// robustness.json's statistics leave them out); if not, one failed sample
// fails the candidate, as a failed nominal run does.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "scaratune/core/fields.h"
#include "scaratune/evaluation/candidate.h"
#include "scaratune/evaluation/executor.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/study/parameters.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// ∂/∂u of a cost result's numbers, u the parameters on the unit cube
// (parameters.h), as a GradientEvaluator gives them (gradient.h).
struct CostGradient {
  std::vector<double> cost;
  std::vector<std::vector<double>> objective_terms;    // per term
  std::vector<std::vector<double>> constraint_values;  // per constraint, of g_i
  // Why these parts (zeros) are not the gradient at this point; "" if they are.
  std::string not_differentiable;
};

struct CostResult {
  double cost = 0.0;
  std::vector<double> objective_terms;
  std::vector<double> constraint_values;  // g_i, feasible if ≤ 0
  bool feasible = true;
  bool failed = false;        // simulation failure or rejected candidate
  std::string failure;        // why
  // "rejected", "diverged", "max_steps", "non_finite", "internal"; "" if not
  // failed; "cancelled" if its runs were not run because the study was
  // stopped (never journaled, so a resumed study runs it).
  std::string failure_kind;
  // Metrics of every simulated nominal run, keyed by (scenario, controller).
  std::map<std::pair<std::size_t, std::size_t>, RunMetrics> metrics;
  // Each term's statistic over the uncertainty set, before weight and scale:
  // objective terms, then constraints; nullopt for a nominal term. Empty if
  // no term is over the uncertainty set.
  std::vector<std::optional<double>> uncertain_values;
  // Failed samples (see above).
  long failed_samples = 0;
  // Set by a GradientEvaluator only.
  std::optional<CostGradient> gradient;
};

// The fields of a cost result and of its gradient as the journal stores them
// (journal.cc's codecs loop over these lists; its version counts them), in
// key order: the journal's text keeps nlohmann's sorted keys. A field flagged
// kOnlyWithUncertainty is stored only when uncertain_values is not empty; a
// std::optional one only when it is set.
enum CostResultFieldFlag : unsigned { kOnlyWithUncertainty = 1u << 0 };
inline bool HasUncertainty(const CostResult& r) { return !r.uncertain_values.empty(); }
inline constexpr auto kCostGradientFields = std::make_tuple(
    MakeField("constraint_values", &CostGradient::constraint_values), MakeField("cost", &CostGradient::cost),
    MakeField("not_differentiable", &CostGradient::not_differentiable),
    MakeField("objective_terms", &CostGradient::objective_terms));
inline constexpr auto kCostResultFields = std::make_tuple(
    MakeField("constraint_values", &CostResult::constraint_values), MakeField("cost", &CostResult::cost),
    MakeField("failed", &CostResult::failed),
    MakeField("failed_samples", &CostResult::failed_samples, kOnlyWithUncertainty),
    MakeField("failure", &CostResult::failure), MakeField("failure_kind", &CostResult::failure_kind),
    MakeField("feasible", &CostResult::feasible), MakeField("gradient", &CostResult::gradient),
    MakeField("metrics", &CostResult::metrics), MakeField("objective_terms", &CostResult::objective_terms),
    MakeField("uncertain_values", &CostResult::uncertain_values, kOnlyWithUncertainty));

// The result of a candidate whose runs were not run because the study was stopped.
inline bool IsCancelled(const CostResult& r) { return r.failure_kind == "cancelled"; }

// The failure kind of a run that ended with `status`: "diverged" (non-finite
// state, bound exceeded, step size underflow, Newton failure at a fixed step,
// singular sensitivity matrix), "max_steps", or "internal" (an exception in
// the run, or ok without metrics).
const char* FailureKind(SolverStatus status);

// Reduces the metrics of the runs of a study to the cost of its tuning block.
// `runs` must hold every (scenario, controller) pair the terms name.
CostResult CostFromRuns(const Study& study, const TuningOptions& tuning, const std::vector<RunRecord>& runs);

// The cost of the study's own point (its tuning block at the spec's values)
// by the code path `tune` uses: from `runs` (SimulateStudy of the study) where
// every term is nominal; through an Evaluator where a term is over the
// uncertainty set (its samples simulated on all cores).
CostResult SpecCost(const Study& study, const std::vector<RunRecord>& runs);

// Value of one nominal term from the nominal runs (nullopt if a needed run failed).
std::optional<double> TermValue(const MetricTerm& term, const std::vector<RunRecord>& runs, std::size_t controllers);

// A candidate's runs are requests to a RunExecutor (executor.h) carried out
// by a CandidateTask (candidate.h): one batch of candidates is one call, so
// threads (or ranks) share all of its runs.
class Evaluator {
 public:
  // `executor`: where batches run; null: ThreadExecutor(tuning.threads).
  // Throws SpecError unless the study has a tuning block and keeps every
  // rule (CheckStudy, spec.h).
  explicit Evaluator(const Study& study, std::shared_ptr<const RunExecutor> executor = nullptr);

  const Study& study() const { return study_; }
  const ParameterSpace& space() const { return space_; }
  const nlohmann::json& resolved() const { return resolved_; }
  // The metrics the cost's terms use: the only ones computed.
  const MetricSet& needed_metrics() const { return task_.metrics(); }
  const RunExecutor& executor() const { return *executor_; }
  const CandidateTask& task() const { return task_; }

  // `parallel_runs`: the candidate's runs go to the executor; otherwise they
  // run one after the other on the calling thread.
  CostResult Evaluate(const std::vector<double>& values, bool parallel_runs = true) const;
  // The candidate's runs on `executor` (a job's, RunExecutor::RunJobs).
  CostResult Evaluate(const std::vector<double>& values, const RunExecutor& executor) const;
  // Every run of every candidate as one batch on the executor; costs in batch order.
  std::vector<CostResult> EvaluateBatch(const std::vector<std::vector<double>>& batch) const;
  // The same batch on another executor (a caller's thread count, say).
  std::vector<CostResult> EvaluateBatch(const std::vector<std::vector<double>>& batch,
                                        const RunExecutor& executor) const;
  // Evaluate with every metric of the runs, not only the cost's (for reports
  // of a chosen point: same cost, more metrics).
  CostResult EvaluateWithAllMetrics(const std::vector<double>& values) const;
  // The study a candidate describes (throws SpecError if the rules reject it).
  Study CandidateStudy(const std::vector<double>& values) const { return task_.CandidateStudy(values); }

 private:
  std::vector<CostResult> Run(const std::vector<std::vector<double>>& batch, const RunTask& task,
                              const RunExecutor& executor) const;

  Study study_;
  TuningOptions tuning_;
  ParameterSpace space_;
  nlohmann::json resolved_;
  std::vector<std::pair<std::size_t, std::size_t>> needed_runs_;   // nominal
  std::vector<std::pair<std::size_t, std::size_t>> sampled_runs_;  // on every uncertainty sample
  long samples_ = 0;
  CandidateTask task_;
  CandidateTask all_metrics_task_;
  std::shared_ptr<const RunExecutor> executor_;
};

}  // namespace scaratune
