#include "scaratune/cost.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace scaratune {

using nlohmann::json;

namespace {

const RunRecord* FindRun(const std::vector<RunRecord>& runs, std::size_t scenario, std::size_t controller) {
  for (const RunRecord& r : runs) {
    if (r.scenario == scenario && r.controller == controller) return &r;
  }
  return nullptr;
}

std::set<std::pair<std::size_t, std::size_t>> NeededRuns(const TuningOptions& t) {
  std::set<std::pair<std::size_t, std::size_t>> needed;
  for (const auto* terms : {&t.objective, &t.constraints}) {
    for (const MetricTerm& term : *terms) {
      for (std::size_t s : term.scenarios) needed.insert({s, term.controller});
    }
  }
  return needed;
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

// The larger of two metric values, or a non-finite one if either is: std::max
// drops a NaN (std::max(3.0, NaN) is 3) and a −inf, which must instead reach
// CostFromRuns' finiteness check and fail the candidate as non_finite.
double Worse(double a, double b) {
  if (!std::isfinite(a)) return a;
  if (!std::isfinite(b)) return b;
  return std::max(a, b);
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

std::optional<double> TermValue(const MetricTerm& term, const std::vector<RunRecord>& runs, std::size_t) {
  double aggregate = 0.0;
  for (std::size_t k = 0; k < term.scenarios.size(); ++k) {
    const RunRecord* run = FindRun(runs, term.scenarios[k], term.controller);
    if (!run || !run->metrics) return std::nullopt;
    const auto joint_value = [&](int j) {
      const std::optional<double> v = MetricValue(*run->metrics, term.metric, j);
      // A null metric takes the penalty; a non-finite one makes the term non-finite (a failure).
      return v ? *v : term.penalty;
    };
    double v = 0.0;
    switch (term.joint) {
      case JointSelector::kJoint1:
        v = joint_value(0);
        break;
      case JointSelector::kJoint2:
        v = joint_value(1);
        break;
      case JointSelector::kMax:
        v = Worse(joint_value(0), joint_value(1));
        break;
      case JointSelector::kSum:
        v = term.metric == "control_energy" ? joint_value(0) : joint_value(0) + joint_value(1);
        break;
    }
    if (term.aggregate == Aggregate::kWorst) {
      aggregate = k == 0 ? v : Worse(aggregate, v);
    } else {
      aggregate += v / static_cast<double>(term.scenarios.size());
    }
  }
  return aggregate;
}

CostResult CostFromRuns(const Study& study, const TuningOptions& tuning, const std::vector<RunRecord>& runs) {
  CostResult out;
  for (const RunRecord& r : runs) {
    if (r.cancelled) return FailedCost(tuning, "cancelled", "not evaluated: the study was stopped");
    if (!r.rejection.empty()) return FailedCost(tuning, "rejected", "rejected candidate: " + r.rejection);
    if (r.metrics) out.metrics[{r.scenario, r.controller}] = *r.metrics;
  }
  for (const auto& [s, c] : NeededRuns(tuning)) {
    const RunRecord* run = FindRun(runs, s, c);
    if (!run || run->result.status != SolverStatus::kOk || !run->metrics) {
      const std::string kind = run ? FailureKind(run->result.status) : "internal";
      CostResult failed = FailedCost(
          tuning, kind, "run " + study.scenarios[s].name + " x " + study.controllers[c].name + ": " +
                      (run ? std::string(ToString(run->result.status)) + " at t = " +
                                 std::to_string(run->result.t_stop) + " s: " + run->result.message
                           : std::string("not simulated")));
      failed.metrics = std::move(out.metrics);
      return failed;
    }
  }
  // Every term's value must be finite: a NaN or ±inf one would otherwise be
  // hidden by a max below, or turn a constraint into g = −inf (satisfied).
  bool finite = true;
  out.cost = 0.0;
  for (const MetricTerm& term : tuning.objective) {
    const double value = *TermValue(term, runs, study.controllers.size());
    const double v = term.weight * value / term.scale;
    finite = finite && std::isfinite(value) && std::isfinite(v);
    out.objective_terms.push_back(v);
    out.cost += v;
  }
  for (const MetricTerm& term : tuning.constraints) {
    const double v = *TermValue(term, runs, study.controllers.size());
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
    for (const MetricTerm& term : *terms) set.Add(term.metric);
  }
  return set;
}

}  // namespace

Evaluator::Evaluator(const Study& study, std::shared_ptr<const RunExecutor> executor)
    : study_(study),
      tuning_(*study.tuning),
      space_(study.tuning->parameters),
      resolved_(ResolvedJson(study)),
      task_(resolved_, study.tuning->parameters, MetricsOfTerms(*study.tuning), study.file),
      all_metrics_task_(resolved_, study.tuning->parameters, MetricSet::All(), study.file),
      executor_(executor ? std::move(executor) : std::make_shared<ThreadExecutor>(study.tuning->threads)) {
  for (const auto& run : NeededRuns(tuning_)) needed_runs_.push_back(run);
}

std::vector<CostResult> Evaluator::Run(const std::vector<std::vector<double>>& batch, const RunTask& task,
                                       const RunExecutor& executor) const {
  std::vector<RunRequest> requests;
  requests.reserve(batch.size() * needed_runs_.size());
  for (std::size_t c = 0; c < batch.size(); ++c) {
    for (const auto& [scenario, controller] : needed_runs_) requests.push_back({c, scenario, controller, -1});
  }
  std::vector<RunRecord> records;
  executor.Execute(task, batch, requests, &records);
  std::vector<CostResult> out;
  out.reserve(batch.size());
  const std::size_t per = needed_runs_.size();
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

}  // namespace scaratune
