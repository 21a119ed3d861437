// Tuning studies: minimise the cost of cost.h over the parameter space.
// One file per optimizer library behind the types below:
//  - NLopt (nlopt_backend.h): derivative-free, local or global;
//  - Ceres (ceres_backend.h): Levenberg–Marquardt on sampled residuals;
//  - pagmo (pagmo_backend.h): population search, a generation per batch.
// Every evaluation is recorded; `best` is the feasible evaluation of least
// cost (the least cost overall if none is feasible).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/cost.h"

namespace scaratune {

struct EvaluationRecord {
  long evaluation = 0;  // 1-based, in the deterministic order of the study
  std::vector<double> values;
  CostResult result;
};

struct TuningSummary {
  std::string library;
  std::string algorithm;
  std::string termination_reason;  // NLopt result name or Ceres termination type
  std::string message;
  long evaluations = 0;
  int threads = 1;
  double wall_time_s = 0.0;
  nlohmann::json details;  // per-phase information

  std::string BriefReport() const;
};

struct TuningResult {
  TuningSummary summary;
  EvaluationRecord baseline;
  EvaluationRecord best;  // its metrics: those of the cost's terms
  // Every metric of the best point's runs (simulated once more at the end,
  // for the console and warnings; not in the journal).
  std::map<std::pair<std::size_t, std::size_t>, RunMetrics> best_all_metrics;
  std::vector<EvaluationRecord> history;
};

class Journal;

// What a study tells its progress callback after each evaluation.
struct TuneProgress {
  // "main", "restart 2 of 4", "local polish", "sub-run 3 of 10 main", ...
  std::string phase;
  long done = 0;    // evaluations of the study so far (baseline excluded); never restarts between phases
  long budget = 0;  // evaluations the whole study may take (an upper bound; 0 if unknown)
  // Least cost (of the current sub-problem) among feasible evaluations so far; none while nothing was feasible.
  std::optional<double> best_feasible_cost;
};

struct TuneControl {
  // Called after each evaluation, never concurrently (parallel restarts call
  // it from their threads under a lock).
  std::function<void(const TuneProgress&)> progress;
  const std::atomic<bool>* stop = nullptr;  // set to stop the study early
  // Every evaluation goes through it (journal.h): stored results are
  // replayed, new ones appended. Null: no journal.
  Journal* journal = nullptr;
  // Where the runs execute (executor.h; the MPI ranks of cluster.h). Null:
  // the threads of tuning.threads.
  std::shared_ptr<const RunExecutor> executor;
};

// Throws SpecError for a study without tuning objectives (CheckTunable), one
// that breaks a rule (CheckStudy, spec.h) or one the backends reject
// (CheckSearch, study_check.h).
TuningResult Tune(const Study& study, const TuneControl& control = TuneControl());

// Throws SpecError (at /tuning or /tuning/objective) unless the study has a
// tuning block with objective terms, as Tune and a tuning cost need.
void CheckTunable(const Study& study);

// Failed evaluations by CostResult::failure_kind, and "total".
std::map<std::string, long> CountFailures(const std::vector<EvaluationRecord>& records);

// A scalarised problem over the evaluations of an Evaluator: minimise
// objective(r) subject to g_i(r) ≤ 0. Tuning: the cost and the tuning
// constraints; Pareto: one objective with ε bounds on the others.
struct ScalarProblem {
  std::function<double(const CostResult&)> objective;
  std::vector<std::function<double(const CostResult&)>> constraints;
  // ∂/∂u of the above from a result's gradient (gradient.h); unset where the
  // problem has none (gradient algorithms need them).
  std::function<std::vector<double>(const CostResult&)> objective_gradient;
  std::vector<std::function<std::vector<double>(const CostResult&)>> constraint_gradients;
};
ScalarProblem TuningProblem(const TuningOptions& tuning);

// Feasible for the problem: not failed and every g_i ≤ 0.
bool ProblemFeasible(const ScalarProblem& problem, const CostResult& r);
// a before b: feasible first, then the lesser objective.
bool ProblemBetter(const ScalarProblem& problem, const CostResult& a, const CostResult& b);
// The best record by ProblemBetter (null if there are none).
const EvaluationRecord* BestOf(const ScalarProblem& problem, const std::vector<EvaluationRecord>& records);

// The tuning block's strategy in words (NloptStrategyDescription, "pagmo ...",
// or for Ceres "Levenberg-Marquardt (Ceres, at most 50 iterations)").
std::string StrategyDescription(const TuningOptions& tuning);

}  // namespace scaratune
