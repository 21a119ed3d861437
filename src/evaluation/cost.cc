#include "scaratune/evaluation/cost.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "evaluation/term_reduction.h"
#include "scaratune/uncertainty/statistics.h"

namespace scaratune {

using nlohmann::json;

namespace {

// The nominal run of (scenario, controller).
const RunRecord* FindRun(const std::vector<RunRecord>& runs, std::size_t scenario, std::size_t controller) {
  for (const RunRecord& r : runs) {
    if (r.sample < 0 && r.scenario == scenario && r.controller == controller) return &r;
  }
  return nullptr;
}

// Pairs the nominal terms (over_uncertainty false) or the uncertainty terms need.
std::set<std::pair<std::size_t, std::size_t>> NeededRuns(const TuningOptions& t, bool over_uncertainty) {
  std::set<std::pair<std::size_t, std::size_t>> needed;
  for (const auto* terms : {&t.objective, &t.constraints}) {
    for (const MetricTerm& term : *terms) {
      if (term.over_uncertainty != over_uncertainty) continue;
      for (std::size_t s : term.scenarios) needed.insert({s, term.controller});
    }
  }
  return needed;
}

bool RunFailed(const RunRecord* run) {
  return !run || !run->rejection.empty() || run->result.status != SolverStatus::kOk || !run->metrics;
}

std::string RunFailure(const Study& study, std::size_t s, std::size_t c, const RunRecord* run) {
  std::string why = "run " + study.scenarios[s].name + " x " + study.controllers[c].name + ": ";
  if (!run) return why + "not simulated";
  if (!run->rejection.empty()) return why + "rejected sample: " + run->rejection;
  return why + ToString(run->result.status) + " at t = " + std::to_string(run->result.t_stop) + " s: " +
         run->result.message;
}

const char* RunFailureKind(const RunRecord* run) {
  if (!run) return "internal";
  if (!run->rejection.empty()) return "rejected";
  return FailureKind(run->result.status);
}

// A failed or rejected candidate: failure_cost, infeasible, every constraint violated.
CostResult FailedCost(const TuningOptions& tuning, const std::string& kind, const std::string& why) {
  CostResult out;
  out.failed = true;
  out.feasible = false;
  out.failure = why;
  out.failure_kind = kind;
  out.cost = tuning.failure_cost;
  out.objective_terms.assign(tuning.objective.size(), 0.0);
  out.constraint_values.assign(tuning.constraints.size(), 1.0);
  return out;
}

}  // namespace

const char* FailureKind(SolverStatus status) {
  switch (status) {
    case SolverStatus::kNonFiniteState:
    case SolverStatus::kBoundExceeded:
    case SolverStatus::kStepSizeUnderflow:
    case SolverStatus::kNewtonFailure:
    case SolverStatus::kSingularSensitivity:
      return "diverged";
    case SolverStatus::kMaxSteps:
      return "max_steps";
    case SolverStatus::kOk:  // ok without metrics: the run's own code failed
    case SolverStatus::kInternalError:
      return "internal";
  }
  return "internal";
}

namespace {

// `find(scenario, controller)` gives the run (or null).
template <typename Find>
std::optional<double> TermValueOf(const MetricTerm& term, const Find& find) {
  return internal::ReduceTerm<double>(
      term, [&](std::size_t s, std::size_t c, int j) -> std::optional<std::optional<double>> {
        const RunRecord* run = find(s, c);
        if (!run || !run->metrics) return std::nullopt;
        // A null metric takes the penalty; a non-finite one makes the term non-finite (a failure).
        return MetricValue(*run->metrics, term.metric, j);
      });
}

// The runs of one uncertainty sample, by (scenario, controller).
class SampleRuns {
 public:
  void Add(const RunRecord* run) { runs_.push_back(run); }
  const RunRecord* operator()(std::size_t scenario, std::size_t controller) const {
    for (const RunRecord* r : runs_) {
      if (r->scenario == scenario && r->controller == controller) return r;
    }
    return nullptr;
  }

 private:
  std::vector<const RunRecord*> runs_;
};

struct UncertainOutcome {
  std::vector<std::optional<double>> values;  // per term, objective terms first
  long failed_samples = 0;
  std::optional<CostResult> failed;  // set if the candidate fails
};

// `pairs`: NeededRuns(tuning, true).
UncertainOutcome UncertainTermValues(const Study& study, const TuningOptions& tuning,
                                     const std::set<std::pair<std::size_t, std::size_t>>& pairs,
                                     const std::vector<RunRecord>& runs) {
  UncertainOutcome out;
  const std::size_t n = static_cast<std::size_t>(study.uncertainty->samples);
  std::vector<SampleRuns> samples(n);
  for (const RunRecord& r : runs) {
    if (r.sample >= 0 && static_cast<std::size_t>(r.sample) < n) samples[static_cast<std::size_t>(r.sample)].Add(&r);
  }
  std::vector<const MetricTerm*> terms;
  for (const auto* list : {&tuning.objective, &tuning.constraints}) {
    for (const MetricTerm& t : *list) terms.push_back(&t);
  }
  const bool tolerated = std::any_of(terms.begin(), terms.end(), [](const MetricTerm* t) {
    return t->over_uncertainty && t->statistic == SampleStatistic::kFailureRate;
  });
  // values[k][i]: term k on sample i; a sample fails as a whole.
  std::vector<std::vector<double>> values(terms.size(), std::vector<double>(n, 0.0));
  std::vector<bool> failed(n, false);
  std::string kind, why;  // of the last failed sample
  for (std::size_t i = 0; i < n; ++i) {
    std::string sample_kind, sample_why;
    for (const auto& [s, c] : pairs) {
      const RunRecord* run = samples[i](s, c);
      if (RunFailed(run)) {
        sample_kind = RunFailureKind(run);
        sample_why = RunFailure(study, s, c, run);
        break;
      }
    }
    for (std::size_t k = 0; sample_kind.empty() && k < terms.size(); ++k) {
      const MetricTerm& t = *terms[k];
      if (!t.over_uncertainty || t.statistic == SampleStatistic::kFailureRate) continue;
      values[k][i] = *TermValueOf(t, samples[i]);
      if (!std::isfinite(values[k][i])) {
        sample_kind = "non_finite";
        sample_why = "non-finite " + t.metric;
      }
    }
    if (sample_kind.empty()) continue;
    if (!tolerated) {
      out.failed = FailedCost(tuning, sample_kind, "sample " + std::to_string(i) + ": " + sample_why);
      return out;
    }
    failed[i] = true;
    kind = sample_kind;
    why = "sample " + std::to_string(i) + ": " + sample_why;
  }
  out.failed_samples = static_cast<long>(std::count(failed.begin(), failed.end(), true));
  if (static_cast<std::size_t>(out.failed_samples) == n) {
    out.failed = FailedCost(tuning, kind, "every sample failed; " + why);
    return out;
  }
  for (std::size_t k = 0; k < terms.size(); ++k) {
    const MetricTerm& t = *terms[k];
    if (!t.over_uncertainty) {
      out.values.emplace_back();
    } else if (t.statistic == SampleStatistic::kFailureRate) {
      out.values.push_back(static_cast<double>(out.failed_samples) / static_cast<double>(n));
    } else {
      std::vector<double> kept;
      for (std::size_t i = 0; i < n; ++i) {
        if (!failed[i]) kept.push_back(values[k][i]);
      }
      out.values.push_back(ReduceSamples(t.statistic, t.q, kept));
    }
  }
  return out;
}

}  // namespace

std::optional<double> TermValue(const MetricTerm& term, const std::vector<RunRecord>& runs, std::size_t) {
  return TermValueOf(term, [&](std::size_t s, std::size_t c) { return FindRun(runs, s, c); });
}

CostResult CostFromRuns(const Study& study, const TuningOptions& tuning, const std::vector<RunRecord>& runs) {
  CostResult out;
  for (const RunRecord& r : runs) {
    if (r.cancelled) return FailedCost(tuning, "cancelled", "not evaluated: the study was stopped");
    if (!r.rejection.empty() && !r.sample_rejected) {
      return FailedCost(tuning, "rejected", "rejected candidate: " + r.rejection);
    }
    if (r.sample < 0 && r.metrics) out.metrics[{r.scenario, r.controller}] = *r.metrics;
  }
  for (const auto& [s, c] : NeededRuns(tuning, false)) {
    const RunRecord* run = FindRun(runs, s, c);
    if (RunFailed(run)) {
      CostResult failed = FailedCost(tuning, RunFailureKind(run), RunFailure(study, s, c, run));
      failed.metrics = std::move(out.metrics);
      return failed;
    }
  }
  const std::set<std::pair<std::size_t, std::size_t>> sampled = NeededRuns(tuning, true);
  if (!sampled.empty()) {
    UncertainOutcome uncertain = UncertainTermValues(study, tuning, sampled, runs);
    if (uncertain.failed) {
      uncertain.failed->metrics = std::move(out.metrics);
      return *uncertain.failed;
    }
    out.uncertain_values = std::move(uncertain.values);
    out.failed_samples = uncertain.failed_samples;
  }
  const auto value_of = [&](const MetricTerm& term, std::size_t k) {
    return term.over_uncertainty ? *out.uncertain_values[k] : *TermValue(term, runs, study.controllers.size());
  };
  // Every term's value must be finite: a NaN or ±inf one would otherwise be
  // hidden by a max below, or turn a constraint into g = −inf (satisfied).
  bool finite = true;
  out.cost = 0.0;
  for (std::size_t k = 0; k < tuning.objective.size(); ++k) {
    const MetricTerm& term = tuning.objective[k];
    const double value = value_of(term, k);
    const double v = term.weight * value / term.scale;
    finite = finite && std::isfinite(value) && std::isfinite(v);
    out.objective_terms.push_back(v);
    out.cost += v;
  }
  for (std::size_t k = 0; k < tuning.constraints.size(); ++k) {
    const MetricTerm& term = tuning.constraints[k];
    const double v = value_of(term, tuning.objective.size() + k);
    finite = finite && std::isfinite(v);
    double g = -std::numeric_limits<double>::infinity();
    if (term.max) g = std::max(g, (v - *term.max) / term.scale);
    if (term.min) g = std::max(g, (*term.min - v) / term.scale);
    out.constraint_values.push_back(g);
    if (g > 0.0) out.feasible = false;
  }
  finite = finite && std::isfinite(out.cost);
  if (!finite) {
    CostResult failed = FailedCost(tuning, "non_finite", "non-finite metric in an objective term or constraint");
    failed.metrics = std::move(out.metrics);
    return failed;
  }
  return out;
}

namespace {

MetricSet MetricsOfTerms(const TuningOptions& tuning) {
  MetricSet set;
  for (const auto* terms : {&tuning.objective, &tuning.constraints}) {
    for (const MetricTerm& term : *terms) {
      if (!term.metric.empty()) set.Add(term.metric);
    }
  }
  return set;
}

}  // namespace

namespace {

// The study an Evaluator takes: one with a tuning block, keeping every rule
// (a study built or changed in code gets the reader's message at its pointer).
const Study& TunableStudy(const Study& study) {
  if (!study.tuning) throw SpecError(study.file, "/tuning", "missing; an evaluator needs a \"tuning\" block");
  CheckStudy(study);
  return study;
}

}  // namespace

Evaluator::Evaluator(const Study& study, std::shared_ptr<const RunExecutor> executor)
    : study_(TunableStudy(study)),
      tuning_(*study.tuning),
      space_(study.tuning->parameters),
      resolved_(ResolvedJson(study)),
      task_(resolved_, study.tuning->parameters, MetricsOfTerms(*study.tuning), study.file,
            NeededRuns(*study.tuning, true).empty() ? std::nullopt : study.uncertainty),
      all_metrics_task_(task_, MetricSet::All()),
      executor_(executor ? std::move(executor) : std::make_shared<ThreadExecutor>(study.tuning->threads)) {
  for (const auto& run : NeededRuns(tuning_, false)) needed_runs_.push_back(run);
  for (const auto& run : NeededRuns(tuning_, true)) sampled_runs_.push_back(run);
  if (!sampled_runs_.empty()) samples_ = study.uncertainty->samples;
}

std::vector<CostResult> Evaluator::Run(const std::vector<std::vector<double>>& batch, const RunTask& task,
                                       const RunExecutor& executor) const {
  const std::size_t per = needed_runs_.size() + static_cast<std::size_t>(samples_) * sampled_runs_.size();
  std::vector<RunRequest> requests;
  requests.reserve(batch.size() * per);
  for (std::size_t c = 0; c < batch.size(); ++c) {
    for (const auto& [scenario, controller] : needed_runs_) requests.push_back({c, scenario, controller, -1});
    for (long i = 0; i < samples_; ++i) {
      for (const auto& [scenario, controller] : sampled_runs_) requests.push_back({c, scenario, controller, i});
    }
  }
  std::vector<RunRecord> records;
  executor.Execute(task, batch, requests, &records);
  std::vector<CostResult> out;
  out.reserve(batch.size());
  for (std::size_t c = 0; c < batch.size(); ++c) {
    std::vector<RunRecord> runs(std::make_move_iterator(records.begin() + c * per),
                                std::make_move_iterator(records.begin() + (c + 1) * per));
    try {
      out.push_back(CostFromRuns(study_, tuning_, runs));
    } catch (const std::exception& e) {  // Evaluate runs in optimizer callbacks
      out.push_back(FailedCost(tuning_, "internal", std::string("internal error: ") + e.what()));
    }
  }
  return out;
}

CostResult Evaluator::Evaluate(const std::vector<double>& values, bool parallel_runs) const {
  static const SerialExecutor serial;
  return Run({values}, task_, parallel_runs ? *executor_ : serial).front();
}

CostResult Evaluator::Evaluate(const std::vector<double>& values, const RunExecutor& executor) const {
  return Run({values}, task_, executor).front();
}

std::vector<CostResult> Evaluator::EvaluateBatch(const std::vector<std::vector<double>>& batch) const {
  return Run(batch, task_, *executor_);
}

std::vector<CostResult> Evaluator::EvaluateBatch(const std::vector<std::vector<double>>& batch,
                                                 const RunExecutor& executor) const {
  return Run(batch, task_, executor);
}

CostResult Evaluator::EvaluateWithAllMetrics(const std::vector<double>& values) const {
  return Run({values}, all_metrics_task_, *executor_).front();
}

CostResult SpecCost(const Study& study, const std::vector<RunRecord>& runs) {
  const TuningOptions& tuning = *study.tuning;
  if (NeededRuns(tuning, true).empty()) return CostFromRuns(study, tuning, runs);
  const Evaluator evaluator(study);
  return evaluator.Evaluate(evaluator.space().InitialValues());
}

}  // namespace scaratune
