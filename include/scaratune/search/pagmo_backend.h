// Population search with pagmo2 (2.18): sade, de1220, pso_gen, gaco, cmaes,
// xnes (one objective) and nsga2, moead, nspso (2 or 3 objectives) on the
// unit cube of the parameter space.
//
// One generation = one batch: the algorithm is evolved one generation at a
// time (its `memory` option on, so adapted parameters, velocities or the
// covariance carry over exactly as in one long run), and for the algorithms
// that take a batch fitness evaluator in 2.18 (pso_gen, gaco, nsga2, nspso)
// our evaluator hands the generation's candidates to Evaluator::EvaluateBatch
// on all `threads`. The others ask for one candidate at a time (each one's
// runs still in parallel); the result's details say which.
//
// The initial population is the spec's point (the baseline) plus
// population − 1 random points drawn from our seed; then `generations`
// generations. pagmo's own stopping tests (ftol, xtol) are off, so the budget
// is exactly population · (generations + 1) evaluations.
//
// Constraints: gaco takes them natively; every other algorithm sees the
// feasibility rule (Deb): a feasible candidate keeps its objectives, an
// infeasible one gets B_k (1 + ½ V/(1 + V)) in objective k (V = Σ max(0, g_i)),
// a failed one 2 B_k, with B_k = max(failure_cost, 2 · the largest |f_k| of a
// feasible evaluation so far, this batch included): feasible ranks first,
// infeasible ones by total violation.
//
// Journal keys: "<label>/gen <g>/<i>": generation g (0 = the initial
// population) and the candidate's index in the order pagmo asked for it, so
// 1 or 2 threads and a resumed run evaluate the same candidates in the same
// order and give identical results. control.stop is honoured between
// generations; a generation in flight is finished first.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/search/tuner.h"
#include "scaratune/study/pagmo_options.h"

namespace scaratune {

// Objectives (1 for the single-objective algorithms, 2 or 3 otherwise) and
// constraints g_i(r) ≤ 0 over the evaluations of an Evaluator.
struct VectorProblem {
  std::vector<std::function<double(const CostResult&)>> objectives;
  std::vector<std::function<double(const CostResult&)>> constraints;
};

struct PopulationRun {
  std::string reason;   // "generations_done", "interrupted" or "failure: ..."
  std::string message;
  // {"algorithm", "batch_evaluation", "population", "generations" [{"generation",
  // "evaluations" (cumulative), "best" and "median" of the generation's
  // first objective as ranked (feasibility rule)}], ...}
  nlohmann::json details;
  // records->size() after each generation (generation 0 first): the
  // boundaries Pareto runs use for the hypervolume per generation.
  std::vector<std::size_t> generation_ends;
};

// Runs the pagmo algorithm of tuning.optimizer.pagmo on `problem` from
// `start_values`; appends every evaluation to `records` (numbered on from
// its size). `label` is the first part of the journal keys.
PopulationRun MinimizeWithPagmo(const Evaluator& evaluator, const TuningOptions& tuning, const VectorProblem& problem,
                                const std::vector<double>& start_values, const TuneControl& control,
                                const std::string& label, std::vector<EvaluationRecord>* records);

// --max-evaluations N for a pagmo run: the population down to N (not below
// what the algorithm and its options need; nsga2 a multiple of 4) and the
// generations to as many as N allows (at least 1).
void CapPagmoEvaluations(long cap, PagmoOptions* options);

// "gaco: 49 generations of 40 (2000 evaluations), each generation one batch".
std::string PagmoStrategyDescription(const PagmoOptions& options);

// pagmo's own verdict on the options for a problem of `dimension` parameters,
// `objectives` objectives and `constraints` constraints, without evaluating
// anything (the algorithm's checks on a population of dummy fitness): "" if
// it accepts them, else its message.
std::string PagmoCheck(const PagmoOptions& options, std::size_t dimension, std::size_t objectives,
                       std::size_t constraints);

}  // namespace scaratune
