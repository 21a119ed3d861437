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
  EvaluationRecord best;
  std::vector<EvaluationRecord> history;
};

class Journal;

struct TuneControl {
  // Called from the optimizer thread after each evaluation.
  std::function<void(long evaluations, double best_cost)> progress;
  const std::atomic<bool>* stop = nullptr;  // set to stop the study early
  // Every evaluation goes through it (journal.h): stored results are
  // replayed, new ones appended. Null: no journal.
  Journal* journal = nullptr;
};

TuningResult Tune(const Study& study, const TuneControl& control = TuneControl());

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

// The NLopt strategy of the tuning block (restarts, AUGLAG where needed, the
// local polish) on `problem`, from `start_values`; appends every evaluation
// to `records` (numbered on from its size). `label` names the run in journal
// keys ("<label>/<phase>/<index>") and must be unique within a study.
NloptRun MinimizeWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const ScalarProblem& problem,
                           const std::vector<double>& start_values, const TuneControl& control,
                           const std::string& label, std::vector<EvaluationRecord>* records);

// Name of an NLopt result code ("xtol_reached", "roundoff_limited", ...).
const char* NloptResultName(int code);

}  // namespace scaratune
