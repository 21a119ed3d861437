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
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "scaratune/parameters.h"
#include "scaratune/runs.h"
#include "scaratune/spec.h"

namespace scaratune {

struct CostResult {
  double cost = 0.0;
  std::vector<double> objective_terms;
  std::vector<double> constraint_values;  // g_i, feasible if ≤ 0
  bool feasible = true;
  bool failed = false;        // simulation failure or rejected candidate
  std::string failure;        // why
  std::string failure_kind;   // "rejected", "diverged", "max_steps", "non_finite", "internal"; "" if not failed
  // Metrics of every simulated run, keyed by (scenario, controller).
  std::map<std::pair<std::size_t, std::size_t>, RunMetrics> metrics;
};

// Reduces the metrics of the runs of a study to the cost of its tuning block.
// `runs` must hold every (scenario, controller) pair the terms name.
CostResult CostFromRuns(const Study& study, const TuningOptions& tuning, const std::vector<RunRecord>& runs);

// Value of one term from the runs (nullopt if a needed run failed).
std::optional<double> TermValue(const MetricTerm& term, const std::vector<RunRecord>& runs, std::size_t controllers);

class Evaluator {
 public:
  explicit Evaluator(const Study& study);

  const Study& study() const { return study_; }
  const ParameterSpace& space() const { return space_; }
  const nlohmann::json& resolved() const { return resolved_; }

  // `parallel_runs`: simulate the needed runs of this candidate in parallel.
  CostResult Evaluate(const std::vector<double>& values, bool parallel_runs = true) const;
  // The study a candidate describes (throws SpecError if the rules reject it).
  Study CandidateStudy(const std::vector<double>& values) const;
  std::vector<CostResult> EvaluateBatch(const std::vector<std::vector<double>>& batch, int threads) const;

 private:
  Study study_;
  TuningOptions tuning_;
  ParameterSpace space_;
  nlohmann::json resolved_;
  std::vector<std::pair<std::size_t, std::size_t>> needed_runs_;
};

}  // namespace scaratune
