#include "scaratune/search/gradient.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include <ceres/jet.h>

#include "evaluation/term_reduction.h"

namespace scaratune {

namespace gradient_detail {

// A run's metric on Jets, by its row; only the differentiable ones have a Jet
// form (WhyNotDifferentiable rejects the others first).
template <typename J>
std::optional<J> JetMetricValue(const RunMetricsOf<J>& m, const std::string& name, int joint) {
  const MetricField<J>* f = FindMetric<J>(name);
  if (!f || !f->differentiable()) throw std::logic_error("no Jet form of metric " + name);
  return f->Of(m, joint);
}

template <typename J>
std::vector<double> PartsOf(const J& x, std::size_t n, const std::vector<double>& chain) {
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = x.v[static_cast<int>(i)] * chain[i];
  return out;
}

// dvalue/du of each parameter (parameters.h's maps).
std::vector<double> UnitChain(const ParameterSpace& space, const std::vector<double>& values) {
  std::vector<double> chain(space.size());
  for (std::size_t i = 0; i < space.size(); ++i) {
    const ParameterOptions& p = space[i];
    chain[i] = p.scale == ParameterScale::kLog ? values[i] * std::log(p.upper / p.lower) : p.upper - p.lower;
  }
  return chain;
}

// The parts ∂/∂u of the cost, its objective terms and the constraints' g_i
// from the runs' Jet metrics, by the cost's own reduction (ReduceTerm);
// *penalised if a null metric took its term's penalty.
template <typename J>
CostGradient GradientFromJets(const TuningOptions& tuning,
                              const std::map<std::pair<std::size_t, std::size_t>, RunMetricsOf<J>>& jets, std::size_t n,
                              const std::vector<double>& chain, bool* penalised) {
  const auto term_jet = [&](const MetricTerm& term) {
    return *internal::ReduceTerm<J>(
        term,
        [&](std::size_t s, std::size_t c, int j) -> std::optional<std::optional<J>> {
          return JetMetricValue(jets.at({s, c}), term.metric, j);
        },
        penalised);
  };
  CostGradient g;
  J cost = J(0.0);
  for (const MetricTerm& term : tuning.objective) {
    const J v = J(term.weight * term_jet(term) / term.scale);
    g.objective_terms.push_back(PartsOf(v, n, chain));
    cost += v;
  }
  g.cost = PartsOf(cost, n, chain);
  for (const MetricTerm& term : tuning.constraints) {
    const J v = term_jet(term);
    // CostFromRuns' g_i: the larger of the two bounds' violations.
    std::optional<J> constraint;
    if (term.max) constraint = J((v - *term.max) / term.scale);
    if (term.min) {
      const J below = J((*term.min - v) / term.scale);
      if (!constraint || below.a > constraint->a) constraint = below;
    }
    g.constraint_values.push_back(PartsOf(*constraint, n, chain));
  }
  return g;
}

}  // namespace gradient_detail

using namespace gradient_detail;

GradientEvaluator::GradientEvaluator(const Evaluator& evaluator) : evaluator_(evaluator) {
  const Study& study = evaluator.study();
  if (const auto why = WhyNotDifferentiable(study, *study.tuning)) {
    throw std::invalid_argument(study.file + ": " + why->first + ": " + why->second);
  }
  const TuningOptions& tuning = *study.tuning;
  std::set<std::pair<std::size_t, std::size_t>> runs;
  for (const auto* terms : {&tuning.objective, &tuning.constraints}) {
    for (const MetricTerm& term : *terms) {
      for (std::size_t s : term.scenarios) runs.insert({s, term.controller});
    }
  }
  runs_.assign(runs.begin(), runs.end());
  for (const ParameterOptions& p : tuning.parameters) {
    const auto [controller, relative] = *ControllerPointer(p.path, study.controllers.size());
    controller_.push_back(controller);
    relative_.push_back(relative);
  }
}

CostResult GradientEvaluator::WithoutGradient(CostResult result, const std::string& why) const {
  const std::size_t n = evaluator_.space().size();
  CostGradient g;
  g.cost.assign(n, 0.0);
  g.objective_terms.assign(result.objective_terms.size(), std::vector<double>(n, 0.0));
  g.constraint_values.assign(result.constraint_values.size(), std::vector<double>(n, 0.0));
  g.not_differentiable = why;
  result.gradient = std::move(g);
  return result;
}

CostResult GradientEvaluator::Evaluate(const std::vector<double>& values, const RunExecutor* executor) const {
  const RunExecutor& on = executor ? *executor : evaluator_.executor();
  // Jet<double, 4> is the integrator's own Jacobian type; 12 covers the rest.
  return values.size() <= 4 ? EvaluateOn<4>(values, on) : EvaluateOn<12>(values, on);
}

namespace {

// A successful Jet run's metrics; *at_limit if a peak torque sits at its
// limit (a kink: the gradient is then not exact).
template <typename J>
RunMetricsOf<J> JetRunMetrics(const Study& candidate, const ControllerParams<J>& params,
                              const ScenarioOptions& scenario, const MetricSet& wanted,
                              const SimulationResult<J>& run, bool* at_limit) {
  RunMetricsOf<J> m;
  m.computed = wanted;
  m.has_disturbance = !scenario.disturbances.empty();
  m.joints = ComputeErrorMetrics(run, scenario, candidate.metrics, wanted);
  const ClosedLoop<J> loop(candidate.controller_model, params, scenario);
  if (wanted.Has("control_energy")) m.control_energy = ControlEnergy(loop, run);
  if (wanted.Has("peak_torque")) {
    const std::array<J, 2> peak = PeakTorque(loop, run);
    for (int j = 0; j < 2; ++j) m.joints[j].peak_torque = peak[j];
    for (int j = 0; j < 2 && scenario.actuator.torque_limit; ++j) {
      if (peak[j].a >= (*scenario.actuator.torque_limit)[j] * (1.0 - 1e-9)) *at_limit = true;
    }
  }
  return m;
}

}  // namespace

template <int N>
CostResult GradientEvaluator::EvaluateOn(const std::vector<double>& values, const RunExecutor& executor) const {
  using J = ceres::Jet<double, N>;
  const Study& study = evaluator_.study();
  const TuningOptions& tuning = *study.tuning;
  const ParameterSpace& space = evaluator_.space();
  const std::size_t n = space.size();
  Study candidate;
  try {
    candidate = evaluator_.task().RunStudy(values);
  } catch (const SpecError&) {
    return WithoutGradient(evaluator_.Evaluate(values, false), "rejected candidate");
  }
  const std::vector<double> chain = UnitChain(space, values);
  const MetricSet& wanted = evaluator_.needed_metrics();
  // The runs side by side, each a job of the executor (threads; under MPI, rank 0's threads).
  std::vector<RunRecord> records(runs_.size());
  std::vector<std::optional<RunMetricsOf<J>>> jet_runs(runs_.size());
  std::vector<char> at_limit_of(runs_.size(), 0);
  const auto run_one = [&](int k, const RunExecutor&) {
    const auto [s, c] = runs_[static_cast<std::size_t>(k)];
    RunRecord& record = records[static_cast<std::size_t>(k)];
    record.scenario = s;
    record.controller = c;
    const ScenarioOptions& scenario = candidate.scenarios[s];
    ControllerParams<J> params = CastGains<J>(candidate.controllers[c].params);
    for (std::size_t i = 0; i < n; ++i) {
      if (controller_[i] == c) SetControllerGain(relative_[i], J(values[i], static_cast<int>(i)), &params);
    }
    try {
      const SimulationResult<J> run = Simulate<J>(candidate.controller_model, params, scenario, candidate.simulation);
      record.result.status = run.status;
      record.result.message = run.message;
      record.result.t_stop = run.t_stop;
      if (run.status == SolverStatus::kOk) {
        bool at_limit = false;
        RunMetricsOf<J> m = JetRunMetrics(candidate, params, scenario, wanted, run, &at_limit);
        at_limit_of[k] = at_limit ? 1 : 0;
        record.metrics = ValuesOf(m);
        jet_runs[static_cast<std::size_t>(k)] = std::move(m);
      }
    } catch (const std::exception& e) {  // as SimulateRun: a status, never an exception
      record.result.status = SolverStatus::kInternalError;
      record.result.message = std::string("internal error: ") + e.what();
      record.metrics.reset();
    }
  };
  if (runs_.size() > 1) {
    executor.RunJobs(static_cast<int>(runs_.size()), run_one);
  } else if (!runs_.empty()) {
    run_one(0, executor);
  }
  std::map<std::pair<std::size_t, std::size_t>, RunMetricsOf<J>> jets;
  for (std::size_t k = 0; k < runs_.size(); ++k) {
    if (jet_runs[k]) jets.emplace(runs_[k], std::move(*jet_runs[k]));
  }
  const bool at_limit = std::find(at_limit_of.begin(), at_limit_of.end(), 1) != at_limit_of.end();
  CostResult result = CostFromRuns(study, tuning, records);
  if (result.failed) {
    const std::string why = result.failure;
    return WithoutGradient(std::move(result), why);
  }

  bool penalised = false;
  CostGradient g = GradientFromJets<J>(tuning, jets, n, chain, &penalised);
  if (at_limit) return WithoutGradient(std::move(result), "a peak torque is at the torque limit (a kink)");
  if (penalised) {
    return WithoutGradient(std::move(result), "a null metric takes its term's penalty (never settles or recovers)");
  }
  result.gradient = std::move(g);
  return result;
}

CostResult JournaledEvaluateGradient(const GradientEvaluator& gradient, Journal* journal, const std::string& key,
                                     const std::vector<double>& values, const RunExecutor* executor) {
  std::optional<CostResult> stored = journal ? journal->Lookup(key, values) : std::nullopt;
  if (stored && stored->gradient) return *std::move(stored);
  CostResult result = gradient.Evaluate(values, executor);
  // A key is written once: one stored without its gradient stays as it is.
  if (journal && !stored) journal->Append(key, values, result);
  return result;
}

}  // namespace scaratune
