// Pareto studies: trade-off fronts between 2 or 3 objectives (all minimised).
//  - epsilon_constraint (default): one anchor run per objective (minimise it
//    alone), then for `points` levels ε of each secondary objective between
//    the anchors' values, minimise the first subject to the others ≤ ε, with
//    the NLopt strategy of the tuning block (AUGLAG where the algorithm takes
//    no constraints, then the local polish);
//  - weighted_sum: minimise Σ λ_k f_k / range_k over a lattice of weights;
//  - nsga2, moead, nspso: one pagmo population run on all objectives
//    (pagmo_backend.h), population/generations/seed from tuning.optimizer.
// Every feasible evaluation of every sub-run enters a non-dominated archive:
// the front reported is the non-dominated set of all that was simulated.
// Hypervolume is exact (2 objectives: sweep; 3: slicing along the third).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/search/tuner.h"

namespace scaratune {

// a dominates b: no worse in every objective and better in one.
bool Dominates(const std::vector<double>& a, const std::vector<double>& b);

// Indices of the non-dominated points (duplicates kept once, the first).
std::vector<std::size_t> NonDominated(const std::vector<std::vector<double>>& points);

// Exact hypervolume of the region dominated by `points` and bounded by
// `reference` (points not strictly better than the reference in every
// objective contribute nothing). 2 or 3 objectives.
double Hypervolume(const std::vector<std::vector<double>>& points, const std::vector<double>& reference);

// The front point closest to the ideal point in objectives normalised by the
// front's ranges (the "knee").
std::size_t KneeIndex(const std::vector<std::vector<double>>& front);

// Keeps the non-dominated set of everything inserted.
class ParetoArchive {
 public:
  // Returns true if the point entered the front.
  bool Insert(const EvaluationRecord& record);
  const std::vector<EvaluationRecord>& front() const { return front_; }

 private:
  std::vector<EvaluationRecord> front_;
};

struct ParetoResult {
  std::vector<EvaluationRecord> front;  // sorted by the first objective
  std::vector<double> reference_point;
  bool reference_given = false;
  double hypervolume = 0.0;
  std::size_t knee = 0;
  long evaluations = 0;
  std::map<std::string, long> failures;  // CountFailures of every evaluation of the sub-runs
  EvaluationRecord baseline;
  bool baseline_dominated = false;
  // min over front points of max_k (f_k(point) − f_k(baseline)) / range_k:
  // negative means some front point is better in every objective by at
  // least that fraction of the front's range.
  double baseline_epsilon = 0.0;
  // Among front points that dominate the baseline, the one whose smallest
  // relative improvement min_k (b_k − f_k)/|b_k| is largest (-1 if none).
  long dominating_point = -1;
  std::vector<double> relative_improvement;
  std::vector<nlohmann::json> sub_runs;
  double wall_time_s = 0.0;
  std::string status = "complete";
};

// How a baseline point stands against a front (objectives minimised, range_k > 0):
// the fields of ParetoResult of the same names (baseline_dominated, baseline_epsilon,
// dominating_point, relative_improvement); epsilon is 0 for an empty front.
struct BaselineComparison {
  bool dominated = false;
  double epsilon = 0.0;
  long dominating_point = -1;
  std::vector<double> relative_improvement;
};
BaselineComparison CompareWithFront(const std::vector<std::vector<double>>& front, const std::vector<double>& baseline,
                                    const std::vector<double>& range);

// Throws SpecError for a study without a pareto block (CheckParetoStudy), one
// that breaks a rule (CheckStudy, spec.h) or one the backends reject (CheckSearch).
ParetoResult RunPareto(const Study& study, const TuneControl& control = TuneControl());

// Throws SpecError at /pareto unless the study has a "pareto" block.
void CheckParetoStudy(const Study& study);

// The reference point used when none is given: per objective,
// r_k = m_k + 0.1 (m_k − min_front_k) with m_k = max(baseline_k, max_front_k)
// (+ 1e-12 · max(1, |m_k|) if that range is 0).
std::vector<double> DerivedReferencePoint(const std::vector<std::vector<double>>& front,
                                          const std::vector<double>& baseline);

}  // namespace scaratune
