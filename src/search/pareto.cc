#include "scaratune/search/pareto.h"

#include "scaratune/evaluation/journal.h"
#include "scaratune/search/nlopt_backend.h"
#include "scaratune/search/pagmo_backend.h"
#include "scaratune/search/study_check.h"

#include <algorithm>
#include <chrono>
#include <cmath>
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

ParetoResult RunPareto(const Study& study, const TuneControl& control) {
  CheckSearch(study, study.file);
  const auto start = std::chrono::steady_clock::now();
  const ParetoOptions& pareto = *study.pareto;
  // The evaluator's objective terms are the Pareto objectives, one per term.
  Study scalar = study;
  scalar.tuning->objective = pareto.objectives;
  const TuningOptions& tuning = *scalar.tuning;
  const Evaluator evaluator(scalar, control.executor);
  const std::size_t m = pareto.objectives.size();

  ParetoResult result;
  result.baseline.values = evaluator.space().InitialValues();
  result.baseline.result = JournaledEvaluate(evaluator, control.journal, "pareto/baseline/0", result.baseline.values);

  ParetoArchive archive;
  std::vector<EvaluationRecord> records;
  std::size_t archived = 0;
  const auto absorb = [&]() {
    for (; archived < records.size(); ++archived) archive.Insert(records[archived]);
  };
  const auto tuning_constraints = TuningProblem(tuning).constraints;
  // A failed candidate has no objectives: it costs failure_cost in every sub-run.
  const double failure_cost = tuning.failure_cost;
  const auto objective_k = [failure_cost](std::size_t k) {
    return [k, failure_cost](const CostResult& r) { return r.failed ? failure_cost : r.objective_terms[k]; };
  };
  // Sub-runs the study may take (the interior ones only if an anchor found a feasible point).
  const std::size_t interior = pareto.method == ParetoMethod::kEpsilonConstraint
                                   ? (m == 2 ? pareto.points : pareto.points * pareto.points)
                                   : WeightLattice(m, std::max(1, pareto.points - 1)).size();
  const std::size_t planned = m + interior;
  const long budget = static_cast<long>(planned) * NloptEvaluationBudget(tuning);
  const auto interrupted = [&]() { return control.stop && control.stop->load(); };
  // NLopt sub-runs, numbered on from the ones before. Independent ones (the
  // interior levels or weights) go side by side as the executor's jobs, each
  // into its own records; they are absorbed in their order, so the archive
  // does not depend on where or when they ran.
  struct SubRun {
    std::string label;
    ScalarProblem problem;
  };
  const auto sub_runs = [&](const std::vector<SubRun>& runs) {
    const std::size_t first = result.sub_runs.size();
    const long done_before = static_cast<long>(records.size());
    std::vector<std::vector<EvaluationRecord>> own(runs.size());
    std::vector<std::optional<NloptRun>> ended(runs.size());
    // TuneControl::progress is never called concurrently: one lock over the jobs.
    std::mutex progress_mutex;
    TuneControl job_control = control;
    if (control.progress) {
      job_control.progress = [&](const TuneProgress& p) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        control.progress(p);
      };
    }
    const auto body = [&](int j, const RunExecutor& executor) {
      if (interrupted()) return;
      const std::string key = "sub-run " + std::to_string(first + j + 1);
      ProgressScope scope;
      scope.phase = key + " of " + std::to_string(planned) + " (" + runs[j].label + ")";
      scope.done = done_before;
      scope.budget = budget;
      ended[j] = MinimizeWithNlopt(evaluator, tuning, runs[j].problem, evaluator.space().InitialValues(), job_control,
                                   key, &own[j], scope, &executor);
    };
    const int jobs = static_cast<int>(runs.size());
    if (jobs > 1 && !NloptIsRandomised(tuning.optimizer.algorithm)) {
      evaluator.executor().RunJobs(jobs, body);
    } else {
      for (int j = 0; j < jobs; ++j) body(j, evaluator.executor());
    }
    for (std::size_t j = 0; j < runs.size(); ++j) {
      if (!ended[j]) continue;
      const long offset = static_cast<long>(records.size());
      for (EvaluationRecord& rec : own[j]) {
        rec.evaluation += offset;
        records.push_back(std::move(rec));
      }
      absorb();
      result.sub_runs.push_back({{"run", runs[j].label}, {"evaluations", own[j].size()}, {"reason", ended[j]->reason}});
    }
  };

  const bool population_method =
      pareto.method != ParetoMethod::kEpsilonConstraint && pareto.method != ParetoMethod::kWeightedSum;
  PopulationRun population_run;
  if (population_method) {
    // One pagmo run on all objectives; its every feasible evaluation enters the archive.
    VectorProblem problem;
    for (std::size_t k = 0; k < m; ++k) problem.objectives.push_back(objective_k(k));
    problem.constraints = tuning_constraints;
    population_run = MinimizeWithPagmo(evaluator, tuning, problem, evaluator.space().InitialValues(), control,
                                       std::string("pareto/") + ToString(pareto.method), &records);
    absorb();
    result.sub_runs.push_back({{"run", ToString(pareto.method)},
                               {"evaluations", records.size()},
                               {"reason", population_run.reason},
                               {"message", population_run.message},
                               {"details", population_run.details}});
  }

  // Anchors: each objective alone.
  std::vector<double> lo(m, std::numeric_limits<double>::infinity()), hi(m, -std::numeric_limits<double>::infinity());
  if (!population_method) {
    std::vector<SubRun> anchors;
    for (std::size_t k = 0; k < m; ++k) {
      ScalarProblem p;
      p.objective = objective_k(k);
      p.constraints = tuning_constraints;
      anchors.push_back({"anchor " + std::to_string(k + 1), p});
    }
    sub_runs(anchors);
  }
  for (const EvaluationRecord& e : archive.front()) {
    for (std::size_t k = 0; k < m; ++k) {
      lo[k] = std::min(lo[k], e.result.objective_terms[k]);
      hi[k] = std::max(hi[k], e.result.objective_terms[k]);
    }
  }
  std::vector<double> range(m, 1.0);
  for (std::size_t k = 0; k < m; ++k) {
    if (std::isfinite(lo[k]) && hi[k] > lo[k]) range[k] = hi[k] - lo[k];
  }

  if (!archive.front().empty() && !population_method) {
    if (pareto.method == ParetoMethod::kEpsilonConstraint) {
      // Interior levels of each secondary objective (the anchors hold the ends).
      std::vector<std::vector<double>> levels;
      const auto level = [&](std::size_t k, int i) { return lo[k] + (i + 1.0) / (pareto.points + 1.0) * (hi[k] - lo[k]); };
      if (m == 2) {
        for (int i = 0; i < pareto.points; ++i) levels.push_back({level(1, i)});
      } else {
        for (int i = 0; i < pareto.points; ++i) {
          for (int j = 0; j < pareto.points; ++j) levels.push_back({level(1, i), level(2, j)});
        }
      }
      std::vector<SubRun> interior_runs;
      for (const std::vector<double>& eps : levels) {
        ScalarProblem p;
        p.objective = objective_k(0);
        p.constraints = tuning_constraints;
        std::string label = "epsilon";
        for (std::size_t k = 1; k < m; ++k) {
          const double e = eps[k - 1], scale = range[k];
          p.constraints.push_back(
              [k, e, scale](const CostResult& r) { return r.failed ? 1.0 : (r.objective_terms[k] - e) / scale; });
          label += " " + std::to_string(e);
        }
        interior_runs.push_back({label, p});
      }
      sub_runs(interior_runs);
    } else {
      std::vector<SubRun> interior_runs;
      for (const std::vector<double>& w : WeightLattice(m, std::max(1, pareto.points - 1))) {
        ScalarProblem p;
        p.objective = [w, range, failure_cost](const CostResult& r) {
          if (r.failed) return failure_cost;
          double s = 0.0;
          for (std::size_t k = 0; k < w.size(); ++k) s += w[k] * r.objective_terms[k] / range[k];
          return s;
        };
        p.constraints = tuning_constraints;
        std::string label = "weights";
        for (double v : w) label += " " + std::to_string(v);
        interior_runs.push_back({label, p});
      }
      sub_runs(interior_runs);
    }
  }

  result.front = archive.front();
  std::sort(result.front.begin(), result.front.end(), [](const EvaluationRecord& a, const EvaluationRecord& b) {
    return a.result.objective_terms < b.result.objective_terms;
  });
  std::vector<std::vector<double>> f;
  for (const EvaluationRecord& e : result.front) f.push_back(e.result.objective_terms);
  // A failed baseline has no objectives; it then stands at the front's worst corner.
  std::vector<double> base = result.baseline.result.objective_terms;
  if (result.baseline.result.failed) {
    for (std::size_t k = 0; k < m; ++k) {
      base[k] = f.empty() ? 0.0 : f[0][k];
      for (const auto& p : f) base[k] = std::max(base[k], p[k]);
    }
  }
  if (pareto.reference_point) {
    result.reference_point = *pareto.reference_point;
    result.reference_given = true;
  } else {
    result.reference_point = DerivedReferencePoint(f, base);
  }
  result.hypervolume = Hypervolume(f, result.reference_point);
  if (population_method) {
    // The hypervolume of the archive after each generation, at the final reference point.
    ParetoArchive so_far;
    std::size_t next = 0;
    json& generations = result.sub_runs[0]["details"]["generations"];
    for (std::size_t g = 0; g < population_run.generation_ends.size() && g < generations.size(); ++g) {
      for (; next < population_run.generation_ends[g]; ++next) so_far.Insert(records[next]);
      std::vector<std::vector<double>> points;
      for (const EvaluationRecord& e : so_far.front()) points.push_back(e.result.objective_terms);
      generations[g]["hypervolume"] = Hypervolume(points, result.reference_point);
      generations[g]["front_points"] = points.size();
    }
  }
  result.knee = KneeIndex(f);
  result.evaluations = static_cast<long>(records.size());
  result.failures = CountFailures(records);
  if (!result.baseline.result.failed) {
    const BaselineComparison c = CompareWithFront(f, base, range);
    result.baseline_dominated = c.dominated;
    result.baseline_epsilon = c.epsilon;
    result.dominating_point = c.dominating_point;
    result.relative_improvement = c.relative_improvement;
  }
  if (interrupted()) result.status = "interrupted";
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace scaratune
