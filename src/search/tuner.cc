#include "scaratune/search/tuner.h"

#include "scaratune/evaluation/journal.h"
#include "scaratune/search/ceres_backend.h"
#include "scaratune/search/nlopt_backend.h"
#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/study_check.h"

#include <algorithm>
#include <chrono>
#include <sstream>

#include <omp.h>

namespace scaratune {

std::string TuningSummary::BriefReport() const {
  std::ostringstream out;
  out << library << " " << algorithm << ": " << termination_reason << " after " << evaluations << " evaluations in "
      << wall_time_s << " s on " << threads << " thread(s)";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

std::map<std::string, long> CountFailures(const std::vector<EvaluationRecord>& records) {
  std::map<std::string, long> counts{{"total", 0}};
  for (const EvaluationRecord& r : records) {
    if (!r.result.failed) continue;
    ++counts["total"];
    ++counts[r.result.failure_kind.empty() ? std::string("internal") : r.result.failure_kind];
  }
  return counts;
}

std::string StrategyDescription(const TuningOptions& tuning) {
  const OptimizerOptions& o = tuning.optimizer;
  if (o.library == OptimizerLibrary::kCeres) {
    return "Levenberg-Marquardt (Ceres, at most " + std::to_string(o.max_iterations) + " iterations)";
  }
  if (o.library == OptimizerLibrary::kPagmo) return "pagmo " + PagmoStrategyDescription(o.pagmo);
  return NloptStrategyDescription(tuning);
}

bool ProblemFeasible(const ScalarProblem& problem, const CostResult& r) {
  if (r.failed) return false;
  for (const auto& g : problem.constraints) {
    if (!(g(r) <= 0.0)) return false;
  }
  return true;
}

bool ProblemBetter(const ScalarProblem& problem, const CostResult& a, const CostResult& b) {
  const bool fa = ProblemFeasible(problem, a), fb = ProblemFeasible(problem, b);
  if (fa != fb) return fa;
  return problem.objective(a) < problem.objective(b);
}

const EvaluationRecord* BestOf(const ScalarProblem& problem, const std::vector<EvaluationRecord>& records) {
  const EvaluationRecord* best = nullptr;
  for (const EvaluationRecord& r : records) {
    if (!best || ProblemBetter(problem, r.result, best->result)) best = &r;
  }
  return best;
}

ScalarProblem TuningProblem(const TuningOptions& tuning) {
  ScalarProblem problem;
  problem.objective = [](const CostResult& r) { return r.cost; };
  problem.objective_gradient = [](const CostResult& r) { return r.gradient->cost; };
  for (std::size_t i = 0; i < tuning.constraints.size(); ++i) {
    problem.constraints.push_back([i](const CostResult& r) { return r.constraint_values[i]; });
    problem.constraint_gradients.push_back([i](const CostResult& r) { return r.gradient->constraint_values[i]; });
  }
  return problem;
}

void CheckTunable(const Study& study) {
  if (!study.tuning) throw SpecError(study.file, "/tuning", "missing; tune needs a \"tuning\" block");
  if (study.tuning->objective.empty()) {
    throw SpecError(study.file, "/tuning/objective", "missing; tune needs objective terms");
  }
}

TuningResult Tune(const Study& study, const TuneControl& control) {
  CheckTunable(study);
  CheckStudy(study);
  CheckSearch(study, study.file);
  const auto start = std::chrono::steady_clock::now();
  const TuningOptions& tuning = *study.tuning;
  const Evaluator evaluator(study, control.executor);
  TuningResult result;
  result.summary.threads = tuning.threads > 0 ? tuning.threads : omp_get_max_threads();
  result.baseline.values = evaluator.space().InitialValues();
  result.baseline.result = JournaledEvaluate(evaluator, control.journal, "tune/baseline/0", result.baseline.values);
  if (tuning.optimizer.library == OptimizerLibrary::kPagmo) {
    result.summary.library = "pagmo";
    result.summary.algorithm = ToString(tuning.optimizer.pagmo.algorithm);
    const ScalarProblem scalar = TuningProblem(tuning);
    const VectorProblem problem{{scalar.objective}, scalar.constraints};
    const PopulationRun run = MinimizeWithPagmo(evaluator, tuning, problem, evaluator.space().InitialValues(), control,
                                                "tune", &result.history);
    result.summary.termination_reason = run.reason;
    result.summary.message = run.message;
    result.summary.details = run.details;
  } else if (tuning.optimizer.library == OptimizerLibrary::kCeres) {
    result.summary.library = "ceres";
    result.summary.algorithm = "LEVENBERG_MARQUARDT";
    TuneWithCeres(evaluator, tuning, control, &result);
  } else {
    result.summary.library = "nlopt";
    result.summary.algorithm = tuning.optimizer.algorithm;
    TuneWithNlopt(evaluator, tuning, control, &result);
  }
  // A candidate a stopped executor did not run (a killed MPI worker, a signal) is
  // no evaluation: it is not journaled, a resumed study runs it, and the partial
  // history does not count it (with failure_cost) among the evaluations.
  result.history.erase(std::remove_if(result.history.begin(), result.history.end(),
                                      [](const EvaluationRecord& r) { return IsCancelled(r.result); }),
                       result.history.end());
  for (std::size_t i = 0; i < result.history.size(); ++i) result.history[i].evaluation = static_cast<long>(i) + 1;
  const ScalarProblem problem = TuningProblem(tuning);
  const EvaluationRecord* best = BestOf(problem, result.history);
  result.best = best && ProblemBetter(problem, best->result, result.baseline.result) ? *best : result.baseline;
  result.best_all_metrics = evaluator.EvaluateWithAllMetrics(result.best.values).metrics;
  result.summary.evaluations = static_cast<long>(result.history.size());
  result.summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace scaratune
