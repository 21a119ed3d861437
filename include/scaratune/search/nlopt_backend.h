// The NLopt backend of tuner.h: derivative-free, local or global, on the unit
// cube, any algorithm by name; constraints go to algorithms that take them
// (COBYLA, ISRES, AGS, ORIG_DIRECT) or through AUGLAG with the chosen
// algorithm as the subsidiary; an optional local polish from the best point;
// `restarts` independent starts run side by side on the executor's workers
// (deterministic algorithms) or one after another (randomised ones: NLopt's
// generator is global).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/search/tuner.h"

namespace scaratune {

// The NLopt gradient algorithms a tuning study may name ("LD_MMA", "LD_CCSAQ",
// "LD_SLSQP", "LD_LBFGS", "LD_TNEWTON_PRECOND_RESTART"; gradient.h gives the
// cost's gradient), and their list for messages.
bool IsNloptGradientAlgorithm(const std::string& algorithm);
std::string NloptGradientAlgorithmList();

// Whether NLopt 2.7 knows the algorithm `name`; the derivative-free names
// (GN_..., LN_..., the wrappers), or only the local LN_ ones, for messages.
bool IsNloptAlgorithm(const std::string& name);
std::string NloptDerivativeFreeAlgorithmList(bool local_only);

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
// `executor`: where the runs go (null: the evaluator's); restarts are its
// RunJobs, so they run side by side on threads or ranks.
NloptRun MinimizeWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const ScalarProblem& problem,
                           const std::vector<double>& start_values, const TuneControl& control,
                           const std::string& label, std::vector<EvaluationRecord>* records,
                           const ProgressScope& scope = ProgressScope(), const RunExecutor* executor = nullptr);

// "GN_DIRECT_L under AUGLAG (1500 evaluations), then LN_COBYLA local polish (500)".
std::string NloptStrategyDescription(const TuningOptions& tuning);

// Tune's NLopt path: MinimizeWithNlopt of the tuning problem from the spec's
// point, its evaluations into result->history and its ending into result->summary.
void TuneWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const TuneControl& control,
                   TuningResult* result);

// True for the algorithms that draw from NLopt's global generator: two runs
// of them cannot go side by side.
bool NloptIsRandomised(const std::string& algorithm);

// Name of an NLopt result code ("xtol_reached", "roundoff_limited", ...).
const char* NloptResultName(int code);

}  // namespace scaratune
