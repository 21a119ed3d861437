// Tuning studies: minimise the cost of cost.h over the parameter space.
//  - NLopt (derivative-free, local or global) on the unit cube, any algorithm
//    by name; constraints go to algorithms that take them (COBYLA, ISRES,
//    AGS, ORIG_DIRECT) or through AUGLAG with the chosen algorithm as the
//    subsidiary; an optional local polish from the best point; `restarts`
//    independent starts run in parallel (deterministic algorithms) or one
//    after another (randomised ones: NLopt's generator is global).
//  - Ceres (Levenberg–Marquardt with bounds on the unit cube) on sampled
//    tracking-error residuals r = √w_k · e_j(t_k) (and √(w w_k) · tau_j(t_k)),
//    t_k uniform at sample_step plus 20 per decade from 0.1 µs, w_k trapezoid
//    weights, so ½Σr² ≈ ½(ISE + w·control energy); derivatives from
//    ceres::Jet through the templated simulator.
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

#include "scaratune/cost.h"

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
};
ScalarProblem TuningProblem(const TuningOptions& tuning);

struct NloptRun {
  std::string reason;   // of the last phase
  std::string message;  // every phase
  nlohmann::json phases;
};

// Where one run sits in its study, for the progress callback.
struct ProgressScope {
  std::string phase;  // prefix of the phase names ("sub-run 3 of 10"); "" for none
  long done = -1;     // evaluations of the study before this run; -1: records->size()
  long budget = 0;    // evaluations of the whole study; 0: done + this run's own budget
};

// Evaluations one MinimizeWithNlopt run of the tuning block may take: the
// main phase (split over restarts) and the local polish.
long NloptEvaluationBudget(const TuningOptions& tuning);

// The NLopt strategy of the tuning block (restarts, AUGLAG where needed, the
// local polish) on `problem`, from `start_values`; appends every evaluation
// to `records` (numbered on from its size). `label` names the run in journal
// keys ("<label>/<phase>/<index>") and must be unique within a study.
NloptRun MinimizeWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const ScalarProblem& problem,
                           const std::vector<double>& start_values, const TuneControl& control,
                           const std::string& label, std::vector<EvaluationRecord>* records,
                           const ProgressScope& scope = ProgressScope());

// The NLopt strategy in words: "GN_DIRECT_L under AUGLAG (1500 evaluations),
// then LN_COBYLA local polish (500)"; for Ceres "Levenberg-Marquardt (50
// iterations)".
std::string StrategyDescription(const TuningOptions& tuning);

// Name of an NLopt result code ("xtol_reached", "roundoff_limited", ...).
const char* NloptResultName(int code);

}  // namespace scaratune
