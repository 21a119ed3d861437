#include "scaratune/cost.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <omp.h>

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

}  // namespace

std::optional<double> TermValue(const MetricTerm& term, const std::vector<RunRecord>& runs, std::size_t) {
  double aggregate = 0.0;
  for (std::size_t k = 0; k < term.scenarios.size(); ++k) {
    const RunRecord* run = FindRun(runs, term.scenarios[k], term.controller);
    if (!run || !run->metrics) return std::nullopt;
    const auto joint_value = [&](int j) {
      const std::optional<double> v = MetricValue(*run->metrics, term.metric, j);
      // A null metric takes the penalty; a non-finite one makes the cost non-finite (a failure below).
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
        v = std::max(joint_value(0), joint_value(1));
        break;
      case JointSelector::kSum:
        v = term.metric == "control_energy" ? joint_value(0) : joint_value(0) + joint_value(1);
        break;
    }
    if (term.aggregate == Aggregate::kWorst) {
      aggregate = k == 0 ? v : std::max(aggregate, v);
    } else {
      aggregate += v / static_cast<double>(term.scenarios.size());
    }
  }
  return aggregate;
}

CostResult CostFromRuns(const Study& study, const TuningOptions& tuning, const std::vector<RunRecord>& runs) {
  CostResult out;
  for (const RunRecord& r : runs) {
    if (r.metrics) out.metrics[{r.scenario, r.controller}] = *r.metrics;
  }
  for (const auto& [s, c] : NeededRuns(tuning)) {
    const RunRecord* run = FindRun(runs, s, c);
    if (!run || run->result.status != SolverStatus::kOk || !run->metrics) {
      const std::string kind = !run || run->result.status == SolverStatus::kOk ? "internal"
                               : run->result.status == SolverStatus::kMaxSteps ? "max_steps"
                                                                                : "diverged";
      CostResult failed = FailedCost(
          tuning, kind, "run " + study.scenarios[s].name + " x " + study.controllers[c].name + ": " +
                      (run ? std::string(ToString(run->result.status)) + " at t = " +
                                 std::to_string(run->result.t_stop) + " s: " + run->result.message
                           : std::string("not simulated")));
      failed.metrics = std::move(out.metrics);
      return failed;
    }
  }
  out.cost = 0.0;
  for (const MetricTerm& term : tuning.objective) {
    const double v = term.weight * *TermValue(term, runs, study.controllers.size()) / term.scale;
    out.objective_terms.push_back(v);
    out.cost += v;
  }
  for (const MetricTerm& term : tuning.constraints) {
    const double v = *TermValue(term, runs, study.controllers.size());
    double g = -std::numeric_limits<double>::infinity();
    if (term.max) g = std::max(g, (v - *term.max) / term.scale);
    if (term.min) g = std::max(g, (*term.min - v) / term.scale);
    out.constraint_values.push_back(g);
    if (g > 0.0) out.feasible = false;
  }
  bool finite = std::isfinite(out.cost);
  for (double g : out.constraint_values) finite = finite && !std::isnan(g) && g != std::numeric_limits<double>::infinity();
  if (!finite) {
    CostResult failed = FailedCost(tuning, "non_finite", "non-finite metric in an objective term or constraint");
    failed.metrics = std::move(out.metrics);
    return failed;
  }
  return out;
}

Evaluator::Evaluator(const Study& study)
    : study_(study), tuning_(*study.tuning), space_(study.tuning->parameters), resolved_(ResolvedJson(study)) {
  for (const auto& run : NeededRuns(tuning_)) needed_runs_.push_back(run);
}

Study Evaluator::CandidateStudy(const std::vector<double>& values) const {
  json doc = resolved_;
  space_.Apply(values, &doc);
  return ParseStudy(doc, study_.file);
}

CostResult Evaluator::Evaluate(const std::vector<double>& values, bool parallel_runs) const {
  Study candidate;
  try {
    candidate = CandidateStudy(values);
  } catch (const SpecError& e) {
    return FailedCost(tuning_, "rejected", std::string("rejected candidate: ") + e.what());
  } catch (const std::exception& e) {  // Evaluate runs in optimizer callbacks and parallel regions
    return FailedCost(tuning_, "internal", std::string("internal error: ") + e.what());
  }
  std::vector<RunRecord> runs(needed_runs_.size());
  const int n = static_cast<int>(runs.size());
  const int threads = parallel_runs && omp_get_active_level() == 0
                          ? (tuning_.threads > 0 ? tuning_.threads : omp_get_max_threads())
                          : 1;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && n > 1)
  for (int i = 0; i < n; ++i) {
    RunRecord& r = runs[i];
    r.scenario = needed_runs_[i].first;
    r.controller = needed_runs_[i].second;
    SimulateRun(candidate, &r);
  }
  return CostFromRuns(candidate, tuning_, runs);
}

std::vector<CostResult> Evaluator::EvaluateBatch(const std::vector<std::vector<double>>& batch, int threads) const {
  std::vector<CostResult> out(batch.size());
  const int n = static_cast<int>(batch.size());
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (int i = 0; i < n; ++i) {
    try {  // never let an exception leave the parallel region
      out[i] = Evaluate(batch[i], false);
    } catch (const std::exception& e) {
      out[i] = FailedCost(tuning_, "internal", std::string("internal error: ") + e.what());
    }
  }
  return out;
}

}  // namespace scaratune
