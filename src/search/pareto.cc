#include "scaratune/search/pareto.h"

#include "scaratune/evaluation/journal.h"
#include "scaratune/search/nlopt_backend.h"
#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/study_check.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <numeric>
#include <optional>

namespace scaratune {

using nlohmann::json;

bool Dominates(const std::vector<double>& a, const std::vector<double>& b) {
  bool better = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    if (a[k] < b[k]) better = true;
  }
  return better;
}

std::vector<std::size_t> NonDominated(const std::vector<std::vector<double>>& points) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    bool keep = true;
    for (std::size_t j = 0; j < points.size() && keep; ++j) {
      if (j == i) continue;
      if (Dominates(points[j], points[i]) || (j < i && points[j] == points[i])) keep = false;
    }
    if (keep) out.push_back(i);
  }
  return out;
}

namespace {

// 2-D hypervolume of points already strictly inside the reference box.
double Hypervolume2(std::vector<std::array<double, 2>> p, double r0, double r1) {
  std::sort(p.begin(), p.end());
  double hv = 0.0;
  double best1 = r1;  // least second objective seen so far (sweeping the first upwards)
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i][1] < best1) {
      // The strip from this point's first objective to the next improving point's.
      double next0 = r0;
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        if (p[j][1] < p[i][1]) {
          next0 = p[j][0];
          break;
        }
      }
      hv += (next0 - p[i][0]) * (r1 - p[i][1]);
      best1 = p[i][1];
    }
  }
  return hv;
}

}  // namespace

double Hypervolume(const std::vector<std::vector<double>>& points, const std::vector<double>& reference) {
  const std::size_t m = reference.size();
  std::vector<std::vector<double>> inside;
  for (const auto& p : points) {
    bool ok = p.size() == m;
    for (std::size_t k = 0; ok && k < m; ++k) ok = p[k] < reference[k];
    if (ok) inside.push_back(p);
  }
  if (inside.empty()) return 0.0;
  if (m == 2) {
    std::vector<std::array<double, 2>> p;
    for (const auto& x : inside) p.push_back({x[0], x[1]});
    return Hypervolume2(p, reference[0], reference[1]);
  }
  // m == 3: slices between consecutive third-objective values.
  std::sort(inside.begin(), inside.end(), [](const auto& a, const auto& b) { return a[2] < b[2]; });
  double hv = 0.0;
  std::vector<std::array<double, 2>> slice;
  for (std::size_t i = 0; i < inside.size(); ++i) {
    slice.push_back({inside[i][0], inside[i][1]});
    const double z_next = i + 1 < inside.size() ? inside[i + 1][2] : reference[2];
    if (z_next > inside[i][2]) hv += Hypervolume2(slice, reference[0], reference[1]) * (z_next - inside[i][2]);
  }
  return hv;
}

std::size_t KneeIndex(const std::vector<std::vector<double>>& front) {
  if (front.empty()) return 0;
  const std::size_t m = front[0].size();
  std::vector<double> lo(m, std::numeric_limits<double>::infinity()), hi(m, -std::numeric_limits<double>::infinity());
  for (const auto& p : front) {
    for (std::size_t k = 0; k < m; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < front.size(); ++i) {
    double d = 0.0;
    for (std::size_t k = 0; k < m; ++k) {
      const double range = hi[k] - lo[k];
      const double v = range > 0.0 ? (front[i][k] - lo[k]) / range : 0.0;
      d += v * v;
    }
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

bool ParetoArchive::Insert(const EvaluationRecord& record) {
  if (!record.result.feasible || record.result.failed) return false;
  const std::vector<double>& f = record.result.objective_terms;
  for (double v : f) {
    if (!std::isfinite(v)) return false;
  }
  for (const EvaluationRecord& p : front_) {
    if (Dominates(p.result.objective_terms, f) || p.result.objective_terms == f) return false;
  }
  front_.erase(std::remove_if(front_.begin(), front_.end(),
                              [&](const EvaluationRecord& p) { return Dominates(f, p.result.objective_terms); }),
               front_.end());
  front_.push_back(record);
  return true;
}

std::vector<double> DerivedReferencePoint(const std::vector<std::vector<double>>& front,
                                          const std::vector<double>& baseline) {
  const std::size_t m = baseline.size();
  std::vector<double> ref(m);
  for (std::size_t k = 0; k < m; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = baseline[k];
    for (const auto& p : front) {
      lo = std::min(lo, p[k]);
      hi = std::max(hi, p[k]);
    }
    if (!std::isfinite(lo)) lo = hi;
    const double range = hi - lo;
    ref[k] = range > 0.0 ? hi + 0.1 * range : hi + 1e-12 * std::max(1.0, std::abs(hi));
  }
  return ref;
}

namespace {

// Weight vectors on the simplex lattice with `divisions` steps.
std::vector<std::vector<double>> WeightLattice(std::size_t m, int divisions) {
  std::vector<std::vector<double>> out;
  if (m == 2) {
    for (int i = 0; i <= divisions; ++i) out.push_back({static_cast<double>(i) / divisions, 1.0 - static_cast<double>(i) / divisions});
  } else {
    for (int i = 0; i <= divisions; ++i) {
      for (int j = 0; i + j <= divisions; ++j) {
        out.push_back({static_cast<double>(i) / divisions, static_cast<double>(j) / divisions,
                       static_cast<double>(divisions - i - j) / divisions});
      }
    }
  }
  return out;
}

}  // namespace

void CheckParetoStudy(const Study& study) {
  if (!study.pareto) throw SpecError(study.file, "/pareto", "missing; pareto needs a \"pareto\" block");
}

BaselineComparison CompareWithFront(const std::vector<std::vector<double>>& front, const std::vector<double>& baseline,
                                    const std::vector<double>& range) {
  BaselineComparison c;
  const std::size_t m = baseline.size();
  c.epsilon = std::numeric_limits<double>::infinity();
  for (const auto& p : front) {
    if (Dominates(p, baseline)) c.dominated = true;
    double worst = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < m; ++k) worst = std::max(worst, (p[k] - baseline[k]) / range[k]);
    c.epsilon = std::min(c.epsilon, worst);
  }
  if (!std::isfinite(c.epsilon)) c.epsilon = 0.0;
  double best_min = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < front.size(); ++i) {
    if (!Dominates(front[i], baseline)) continue;
    std::vector<double> rel(m);
    double mn = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < m; ++k) {
      rel[k] = baseline[k] != 0.0 ? (baseline[k] - front[i][k]) / std::abs(baseline[k]) : 0.0;
      mn = std::min(mn, rel[k]);
    }
    if (mn > best_min) {
      best_min = mn;
      c.dominating_point = static_cast<long>(i);
      c.relative_improvement = rel;
    }
  }
  return c;
}

namespace {

using CostFunction = std::function<double(const CostResult&)>;

// An NLopt sub-run: its label in the result and its scalarised problem.
struct SubRun {
  std::string label;
  ScalarProblem problem;
};

// One Pareto study, as the steps RunPareto takes: the baseline; the sub-runs
// (one pagmo population run on all objectives, or the anchors, then the
// scalarised problems between them); the objectives' ranges; the front, its
// hypervolume and knee; the baseline against the front. Every evaluation is
// kept in records_ in the order of the sub-runs, and every feasible one enters
// the archive (absorbed in that order, so the front does not depend on where
// or when a sub-run ran).
class ParetoRun {
 public:
  ParetoRun(const Study& study, const TuneControl& control)
      : control_(control),
        pareto_(*study.pareto),
        scalar_(ScalarStudy(study)),
        tuning_(*scalar_.tuning),
        evaluator_(scalar_, control.executor),
        m_(pareto_.objectives.size()),
        tuning_constraints_(TuningProblem(tuning_).constraints),
        planned_(m_ + InteriorRuns()),
        budget_(static_cast<long>(planned_) * NloptEvaluationBudget(tuning_)) {}

  bool population_method() const {
    return pareto_.method != ParetoMethod::kEpsilonConstraint && pareto_.method != ParetoMethod::kWeightedSum;
  }
  bool interrupted() const { return control_.stop && control_.stop->load(); }

  void Baseline();
  void PopulationMethod();
  void Anchors();
  void Ranges();
  void Interior();
  void Front();
  void Hypervolume();
  void Knee();
  void CompareBaseline();
  ParetoResult& result() { return result_; }

 private:
  // The evaluator's objective terms are the Pareto objectives, one per term.
  static Study ScalarStudy(const Study& study) {
    Study scalar = study;
    scalar.tuning->objective = study.pareto->objectives;
    return scalar;
  }
  // Interior sub-runs the study may take (only if an anchor found a feasible point).
  std::size_t InteriorRuns() const {
    return pareto_.method == ParetoMethod::kEpsilonConstraint
               ? (m_ == 2 ? pareto_.points : pareto_.points * pareto_.points)
               : WeightLattice(m_, std::max(1, pareto_.points - 1)).size();
  }
  // Objective k; a failed candidate has no objectives: it costs failure_cost in every sub-run.
  CostFunction Objective(std::size_t k) const {
    return [k, failure_cost = tuning_.failure_cost](const CostResult& r) {
      return r.failed ? failure_cost : r.objective_terms[k];
    };
  }
  std::vector<SubRun> EpsilonConstraintProblems() const;
  std::vector<SubRun> WeightedSumProblems() const;
  void SubRuns(const std::vector<SubRun>& runs);
  void Absorb() {
    for (; archived_ < records_.size(); ++archived_) archive_.Insert(records_[archived_]);
  }

  const TuneControl& control_;
  const ParetoOptions& pareto_;
  const Study scalar_;
  const TuningOptions& tuning_;
  const Evaluator evaluator_;
  const std::size_t m_;
  const std::vector<CostFunction> tuning_constraints_;
  const std::size_t planned_;  // sub-runs
  const long budget_;          // evaluations of all planned sub-runs
  ParetoResult result_;
  ParetoArchive archive_;
  std::vector<EvaluationRecord> records_;
  std::size_t archived_ = 0;   // records_ absorbed into archive_
  PopulationRun population_run_;
  std::vector<double> lo_, hi_, range_;  // of each objective over the anchors' front
  std::vector<std::vector<double>> f_;   // the front's objectives
  std::vector<double> base_;             // the baseline's (a failed one at the front's worst corner)
};

void ParetoRun::Baseline() {
  result_.baseline.values = evaluator_.space().InitialValues();
  result_.baseline.result = JournaledEvaluate(evaluator_, control_.journal, "pareto/baseline/0", result_.baseline.values);
}

// NLopt sub-runs, numbered on from the ones before. Independent ones (the
// interior levels or weights) go side by side as the executor's jobs, each
// into its own records; they are absorbed in their order.
void ParetoRun::SubRuns(const std::vector<SubRun>& runs) {
  const std::size_t first = result_.sub_runs.size();
  const long done_before = static_cast<long>(records_.size());
  std::vector<std::vector<EvaluationRecord>> own(runs.size());
  std::vector<std::optional<NloptRun>> ended(runs.size());
  // TuneControl::progress is never called concurrently: one lock over the jobs.
  std::mutex progress_mutex;
  TuneControl job_control = control_;
  if (control_.progress) {
    job_control.progress = [&](const TuneProgress& p) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      control_.progress(p);
    };
  }
  const auto body = [&](int j, const RunExecutor& executor) {
    if (interrupted()) return;
    const std::string key = "sub-run " + std::to_string(first + j + 1);
    ProgressScope scope;
    scope.phase = key + " of " + std::to_string(planned_) + " (" + runs[j].label + ")";
    scope.done = done_before;
    scope.budget = budget_;
    ended[j] = MinimizeWithNlopt(evaluator_, tuning_, runs[j].problem, evaluator_.space().InitialValues(), job_control,
                                 key, &own[j], scope, &executor);
  };
  const int jobs = static_cast<int>(runs.size());
  if (jobs > 1 && !NloptIsRandomised(tuning_.optimizer.algorithm)) {
    evaluator_.executor().RunJobs(jobs, body);
  } else {
    for (int j = 0; j < jobs; ++j) body(j, evaluator_.executor());
  }
  for (std::size_t j = 0; j < runs.size(); ++j) {
    if (!ended[j]) continue;
    const long offset = static_cast<long>(records_.size());
    for (EvaluationRecord& rec : own[j]) {
      rec.evaluation += offset;
      records_.push_back(std::move(rec));
    }
    Absorb();
    result_.sub_runs.push_back({{"run", runs[j].label}, {"evaluations", own[j].size()}, {"reason", ended[j]->reason}});
  }
}

// nsga2, moead, nspso: one pagmo run on all objectives; its every feasible
// evaluation enters the archive.
void ParetoRun::PopulationMethod() {
  VectorProblem problem;
  for (std::size_t k = 0; k < m_; ++k) problem.objectives.push_back(Objective(k));
  problem.constraints = tuning_constraints_;
  population_run_ = MinimizeWithPagmo(evaluator_, tuning_, problem, evaluator_.space().InitialValues(), control_,
                                      std::string("pareto/") + ToString(pareto_.method), &records_);
  Absorb();
  result_.sub_runs.push_back({{"run", ToString(pareto_.method)},
                              {"evaluations", records_.size()},
                              {"reason", population_run_.reason},
                              {"message", population_run_.message},
                              {"details", population_run_.details}});
}

// The anchors: each objective alone.
void ParetoRun::Anchors() {
  std::vector<SubRun> anchors;
  for (std::size_t k = 0; k < m_; ++k) {
    ScalarProblem p;
    p.objective = Objective(k);
    p.constraints = tuning_constraints_;
    anchors.push_back({"anchor " + std::to_string(k + 1), p});
  }
  SubRuns(anchors);
}

// Each objective's range [lo, hi] over the front so far (the anchors', or the
// population's); 1 where it is empty or flat.
void ParetoRun::Ranges() {
  lo_.assign(m_, std::numeric_limits<double>::infinity());
  hi_.assign(m_, -std::numeric_limits<double>::infinity());
  for (const EvaluationRecord& e : archive_.front()) {
    for (std::size_t k = 0; k < m_; ++k) {
      lo_[k] = std::min(lo_[k], e.result.objective_terms[k]);
      hi_[k] = std::max(hi_[k], e.result.objective_terms[k]);
    }
  }
  range_.assign(m_, 1.0);
  for (std::size_t k = 0; k < m_; ++k) {
    if (std::isfinite(lo_[k]) && hi_[k] > lo_[k]) range_[k] = hi_[k] - lo_[k];
  }
}

// epsilon_constraint: `points` interior levels ε of each secondary objective
// between the anchors' values (the anchors hold the ends); minimise the first
// objective subject to (f_k − ε_k) / range_k ≤ 0.
std::vector<SubRun> ParetoRun::EpsilonConstraintProblems() const {
  std::vector<std::vector<double>> levels;
  const auto level = [&](std::size_t k, int i) { return lo_[k] + (i + 1.0) / (pareto_.points + 1.0) * (hi_[k] - lo_[k]); };
  if (m_ == 2) {
    for (int i = 0; i < pareto_.points; ++i) levels.push_back({level(1, i)});
  } else {
    for (int i = 0; i < pareto_.points; ++i) {
      for (int j = 0; j < pareto_.points; ++j) levels.push_back({level(1, i), level(2, j)});
    }
  }
  std::vector<SubRun> runs;
  for (const std::vector<double>& eps : levels) {
    ScalarProblem p;
    p.objective = Objective(0);
    p.constraints = tuning_constraints_;
    std::string label = "epsilon";
    for (std::size_t k = 1; k < m_; ++k) {
      const double e = eps[k - 1], scale = range_[k];
      p.constraints.push_back(
          [k, e, scale](const CostResult& r) { return r.failed ? 1.0 : (r.objective_terms[k] - e) / scale; });
      label += " " + std::to_string(e);
    }
    runs.push_back({label, p});
  }
  return runs;
}

// weighted_sum: minimise Σ λ_k f_k / range_k over the weight lattice.
std::vector<SubRun> ParetoRun::WeightedSumProblems() const {
  std::vector<SubRun> runs;
  for (const std::vector<double>& w : WeightLattice(m_, std::max(1, pareto_.points - 1))) {
    ScalarProblem p;
    p.objective = [w, range = range_, failure_cost = tuning_.failure_cost](const CostResult& r) {
      if (r.failed) return failure_cost;
      double s = 0.0;
      for (std::size_t k = 0; k < w.size(); ++k) s += w[k] * r.objective_terms[k] / range[k];
      return s;
    };
    p.constraints = tuning_constraints_;
    std::string label = "weights";
    for (double v : w) label += " " + std::to_string(v);
    runs.push_back({label, p});
  }
  return runs;
}

// The scalarised sub-runs between the anchors, if an anchor found a feasible point.
void ParetoRun::Interior() {
  if (archive_.front().empty()) return;
  SubRuns(pareto_.method == ParetoMethod::kEpsilonConstraint ? EpsilonConstraintProblems() : WeightedSumProblems());
}

// The front, sorted by the objectives; a failed baseline has no objectives and
// then stands at the front's worst corner.
void ParetoRun::Front() {
  result_.front = archive_.front();
  std::sort(result_.front.begin(), result_.front.end(), [](const EvaluationRecord& a, const EvaluationRecord& b) {
    return a.result.objective_terms < b.result.objective_terms;
  });
  for (const EvaluationRecord& e : result_.front) f_.push_back(e.result.objective_terms);
  base_ = result_.baseline.result.objective_terms;
  if (result_.baseline.result.failed) {
    for (std::size_t k = 0; k < m_; ++k) {
      base_[k] = f_.empty() ? 0.0 : f_[0][k];
      for (const auto& p : f_) base_[k] = std::max(base_[k], p[k]);
    }
  }
}

// The front's hypervolume at the given reference point or the derived one;
// for a population method also the archive's after each generation, at the
// same point.
void ParetoRun::Hypervolume() {
  if (pareto_.reference_point) {
    result_.reference_point = *pareto_.reference_point;
    result_.reference_given = true;
  } else {
    result_.reference_point = DerivedReferencePoint(f_, base_);
  }
  result_.hypervolume = scaratune::Hypervolume(f_, result_.reference_point);
  if (!population_method()) return;
  ParetoArchive so_far;
  std::size_t next = 0;
  json& generations = result_.sub_runs[0]["details"]["generations"];
  for (std::size_t g = 0; g < population_run_.generation_ends.size() && g < generations.size(); ++g) {
    for (; next < population_run_.generation_ends[g]; ++next) so_far.Insert(records_[next]);
    std::vector<std::vector<double>> points;
    for (const EvaluationRecord& e : so_far.front()) points.push_back(e.result.objective_terms);
    generations[g]["hypervolume"] = scaratune::Hypervolume(points, result_.reference_point);
    generations[g]["front_points"] = points.size();
  }
}

// The knee (KneeIndex) and the evaluation counts.
void ParetoRun::Knee() {
  result_.knee = KneeIndex(f_);
  result_.evaluations = static_cast<long>(records_.size());
  result_.failures = CountFailures(records_);
}

// Where the baseline stands against the front (CompareWithFront); nothing for a failed one.
void ParetoRun::CompareBaseline() {
  if (result_.baseline.result.failed) return;
  const BaselineComparison c = CompareWithFront(f_, base_, range_);
  result_.baseline_dominated = c.dominated;
  result_.baseline_epsilon = c.epsilon;
  result_.dominating_point = c.dominating_point;
  result_.relative_improvement = c.relative_improvement;
}

}  // namespace

ParetoResult RunPareto(const Study& study, const TuneControl& control) {
  CheckParetoStudy(study);
  CheckStudy(study);
  CheckSearch(study, study.file);
  const auto start = std::chrono::steady_clock::now();
  ParetoRun run(study, control);
  run.Baseline();
  if (run.population_method()) {
    run.PopulationMethod();
    run.Ranges();
  } else {
    run.Anchors();
    run.Ranges();
    run.Interior();
  }
  run.Front();
  run.Hypervolume();
  run.Knee();
  run.CompareBaseline();
  ParetoResult& result = run.result();
  if (run.interrupted()) result.status = "interrupted";
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return std::move(result);
}

}  // namespace scaratune
