#include "scaratune/search/nlopt_backend.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <random>

#include <nlopt.h>

#include "scaratune/evaluation/journal.h"
#include "scaratune/search/gradient.h"

namespace scaratune {

namespace {

// The NLopt gradient algorithms a tuning study may name (gradient.h gives the cost's gradient).
constexpr const char* kNloptGradientAlgorithms[] = {"LD_MMA", "LD_CCSAQ", "LD_SLSQP", "LD_LBFGS",
                                                    "LD_TNEWTON_PRECOND_RESTART"};

}  // namespace

std::string NloptGradientAlgorithmList() {
  std::string list;
  for (const char* name : kNloptGradientAlgorithms) list += (list.empty() ? "" : ", ") + std::string(name);
  return list;
}

bool IsNloptGradientAlgorithm(const std::string& algorithm) {
  for (const char* name : kNloptGradientAlgorithms) {
    if (algorithm == name) return true;
  }
  return false;
}

bool IsNloptAlgorithm(const std::string& name) { return nlopt_algorithm_from_string(name.c_str()) >= 0; }

std::string NloptDerivativeFreeAlgorithmList(bool local_only) {
  std::string list;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const std::string name = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(i));
    if (name.size() < 3 || name[1] == 'D') continue;  // GD_, LD_: need gradients
    if (local_only && name.rfind("LN_", 0) != 0) continue;
    list += (list.empty() ? "" : ", ") + name;
  }
  return list;
}

using nlohmann::json;

const char* NloptResultName(int code) {
  switch (code) {
    case NLOPT_SUCCESS:
      return "success";
    case NLOPT_STOPVAL_REACHED:
      return "stopval_reached";
    case NLOPT_FTOL_REACHED:
      return "ftol_reached";
    case NLOPT_XTOL_REACHED:
      return "xtol_reached";
    case NLOPT_MAXEVAL_REACHED:
      return "maxeval_reached";
    case NLOPT_MAXTIME_REACHED:
      return "maxtime_reached";
    case NLOPT_FAILURE:
      return "failure";
    case NLOPT_INVALID_ARGS:
      return "invalid_args";
    case NLOPT_OUT_OF_MEMORY:
      return "out_of_memory";
    case NLOPT_ROUNDOFF_LIMITED:
      return "roundoff_limited";
    case NLOPT_FORCED_STOP:
      return "forced_stop";
    default:
      return "unknown";
  }
}

bool NloptIsRandomised(const std::string& algorithm) {
  for (const char* key : {"RAND", "CRS2", "ISRES", "ESCH", "MLSL", "STOGO"}) {
    if (algorithm.find(key) != std::string::npos) return true;
  }
  return false;
}

namespace {

bool TakesConstraints(const std::string& algorithm) {
  return algorithm == "LN_COBYLA" || algorithm == "GN_ISRES" || algorithm == "GN_AGS" || algorithm == "GN_ORIG_DIRECT" ||
         algorithm == "GN_ORIG_DIRECT_L" || algorithm == "AUGLAG" || algorithm == "LN_AUGLAG" ||
         algorithm == "LD_MMA" || algorithm == "LD_CCSAQ" || algorithm == "LD_SLSQP";
}

// Study-wide count and best feasible objective for the progress callback,
// shared by the phases (and parallel restarts) of one NLopt run.
class ProgressTracker {
 public:
  ProgressTracker(const TuneControl& control, const ScalarProblem& problem, long done, long budget)
      : control_(control), problem_(problem), done_(done), budget_(budget) {}

  void Count(const std::string& phase, const CostResult& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (ProblemFeasible(problem_, r)) {
      const double f = problem_.objective(r);
      if (!best_ || f < *best_) best_ = f;
    }
    if (control_.progress) control_.progress(TuneProgress{phase, done_, budget_, best_});
  }

 private:
  const TuneControl& control_;
  const ScalarProblem& problem_;
  std::mutex mutex_;
  long done_;
  long budget_;
  std::optional<double> best_;
};

// Shared by the NLopt callbacks of one phase.
struct PhaseContext {
  const Evaluator* evaluator = nullptr;
  const GradientEvaluator* gradient = nullptr;  // set for a gradient algorithm
  const RunExecutor* executor = nullptr;  // where this phase's runs go
  const ScalarProblem* problem = nullptr;
  std::vector<EvaluationRecord>* records = nullptr;
  long budget = 0;  // evaluations this phase may add
  long used = 0;
  bool budget_spent = false;
  nlopt_opt opt = nullptr;
  const TuneControl* control = nullptr;
  ProgressTracker* progress = nullptr;
  std::string phase;  // for the progress callback
  long best = -1;  // index into *records (records grow: no pointers)
  std::vector<double> last_unit;
  std::string key_prefix;  // journal keys: key_prefix + index in the phase

  // `with_gradient`: NLopt asks for the gradient at u (it may not, e.g. CCSA's inner iterations).
  const CostResult& Evaluate(unsigned n, const double* u, bool with_gradient = false) {
    if (!records->empty() && last_unit.size() == n && std::equal(last_unit.begin(), last_unit.end(), u) &&
        (!with_gradient || records->back().result.gradient)) {
      return records->back().result;
    }
    last_unit.assign(u, u + n);
    EvaluationRecord rec;
    rec.values = evaluator->space().Values(last_unit);
    const std::string key = key_prefix + std::to_string(used);
    rec.result = with_gradient ? JournaledEvaluateGradient(*gradient, control->journal, key, rec.values, executor)
                               : JournaledEvaluate(*evaluator, control->journal, key, rec.values, executor);
    records->push_back(std::move(rec));
    ++used;
    const long last = static_cast<long>(records->size()) - 1;
    if (best < 0 || ProblemBetter(*problem, (*records)[last].result, (*records)[best].result)) best = last;
    progress->Count(phase, (*records)[last].result);
    if (used >= budget) {
      budget_spent = true;
      nlopt_force_stop(opt);
    }
    if (control->stop && control->stop->load()) nlopt_force_stop(opt);
    return records->back().result;
  }
};

// ∂/∂u into NLopt's array (zeros where the point has none: a failed candidate).
void CopyGradient(const std::vector<double>& parts, unsigned n, double* grad) {
  for (unsigned i = 0; i < n; ++i) grad[i] = i < parts.size() ? parts[i] : 0.0;
}

double NloptObjective(unsigned n, const double* u, double* grad, void* data) {
  auto* ctx = static_cast<PhaseContext*>(data);
  const bool with_gradient = grad && ctx->gradient;
  const CostResult& r = ctx->Evaluate(n, u, with_gradient);
  if (with_gradient) CopyGradient(ctx->problem->objective_gradient(r), n, grad);
  return ctx->problem->objective(r);
}

struct ConstraintData {
  PhaseContext* ctx;
  std::size_t index;
};

double NloptConstraint(unsigned n, const double* u, double* grad, void* data) {
  auto* c = static_cast<ConstraintData*>(data);
  const bool with_gradient = grad && c->ctx->gradient;
  const CostResult& r = c->ctx->Evaluate(n, u, with_gradient);
  if (with_gradient) CopyGradient(c->ctx->problem->constraint_gradients[c->index](r), n, grad);
  return c->ctx->problem->constraints[c->index](r);
}

struct PhaseOutcome {
  int code = NLOPT_FAILURE;
  std::string reason;
};

// One NLopt run of `algorithm` from `start` (unit cube), appending to `records`.
PhaseOutcome RunNloptPhase(const Evaluator& evaluator, const GradientEvaluator* gradient, const RunExecutor& executor,
                           const TuningOptions& tuning,
                           const ScalarProblem& problem, const std::string& algorithm, const std::string& subsidiary,
                           long budget, const std::vector<double>& start, std::uint64_t seed, const TuneControl& control,
                           ProgressTracker* progress, const std::string& phase, const std::string& key_prefix,
                           std::vector<EvaluationRecord>* records) {
  const unsigned n = static_cast<unsigned>(start.size());
  const bool constrained = !problem.constraints.empty();
  const std::string main_algorithm = (constrained && !TakesConstraints(algorithm)) ? "AUGLAG" : algorithm;
  const std::string inner = main_algorithm == "AUGLAG" ? (algorithm == "AUGLAG" ? subsidiary : algorithm) : "";

  nlopt_opt opt = nlopt_create(nlopt_algorithm_from_string(main_algorithm.c_str()), n);
  nlopt_opt local = nullptr;
  PhaseOutcome outcome;
  if (!opt) {
    outcome.reason = "invalid_args";
    return outcome;
  }
  nlopt_srand(seed);
  std::vector<double> lower(n, 0.0), upper(n, 1.0);
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  PhaseContext ctx;
  ctx.evaluator = &evaluator;
  ctx.gradient = gradient;
  ctx.executor = &executor;
  ctx.problem = &problem;
  ctx.records = records;
  ctx.budget = budget;
  ctx.opt = opt;
  ctx.control = &control;
  ctx.progress = progress;
  ctx.phase = phase;
  ctx.key_prefix = key_prefix;
  for (long i = 0; i < static_cast<long>(records->size()); ++i) {
    if (ctx.best < 0 || ProblemBetter(problem, (*records)[i].result, (*records)[ctx.best].result)) ctx.best = i;
  }
  nlopt_set_min_objective(opt, NloptObjective, &ctx);
  std::vector<ConstraintData> cdata;
  cdata.reserve(problem.constraints.size());
  for (std::size_t i = 0; i < problem.constraints.size(); ++i) {
    cdata.push_back({&ctx, i});
    nlopt_add_inequality_constraint(opt, NloptConstraint, &cdata.back(), 0.0);
  }
  nlopt_set_maxeval(opt, static_cast<int>(std::min<long>(budget + 1, std::numeric_limits<int>::max())));
  const OptimizerOptions& o = tuning.optimizer;
  const auto set_tolerances = [&](nlopt_opt target) {
    if (o.max_time_s > 0.0) nlopt_set_maxtime(target, o.max_time_s);
    if (o.xtol_rel > 0.0) nlopt_set_xtol_rel(target, o.xtol_rel);
    if (o.ftol_rel > 0.0) nlopt_set_ftol_rel(target, o.ftol_rel);
    if (o.ftol_abs > 0.0) nlopt_set_ftol_abs(target, o.ftol_abs);
  };
  set_tolerances(opt);
  if (!inner.empty()) {
    local = nlopt_create(nlopt_algorithm_from_string(inner.c_str()), n);
    if (!local) {
      nlopt_destroy(opt);
      outcome.reason = "invalid_args";
      return outcome;
    }
    nlopt_set_maxeval(local, static_cast<int>(std::min<long>(budget + 1, std::numeric_limits<int>::max())));
    set_tolerances(local);
    if (o.xtol_rel <= 0.0 && o.ftol_rel <= 0.0 && o.ftol_abs <= 0.0) nlopt_set_xtol_rel(local, 1e-6);
    nlopt_set_local_optimizer(opt, local);
  }
  std::vector<double> x = start;
  double f = 0.0;
  const nlopt_result code = nlopt_optimize(opt, x.data(), &f);
  outcome.code = code;
  if (code == NLOPT_FORCED_STOP && ctx.budget_spent) {
    outcome.code = NLOPT_MAXEVAL_REACHED;
  }
  outcome.reason = NloptResultName(outcome.code);
  if (control.stop && control.stop->load() && code == NLOPT_FORCED_STOP && !ctx.budget_spent) {
    outcome.reason = "interrupted";
  }
  if (local) nlopt_destroy(local);
  nlopt_destroy(opt);
  return outcome;
}

}  // namespace

std::string NloptStrategyDescription(const TuningOptions& tuning) {
  const OptimizerOptions& o = tuning.optimizer;
  const bool constrained = !tuning.constraints.empty();
  std::string s = o.algorithm;
  if (constrained && !TakesConstraints(o.algorithm)) s += " under AUGLAG";
  if (constrained && o.algorithm == "AUGLAG") s += " with " + (o.local ? o.local->algorithm : std::string("LN_BOBYQA"));
  if (constrained && TakesConstraints(o.algorithm)) s += " (takes the constraints directly)";
  s += " (" + std::to_string(o.max_evaluations) + " evaluations";
  if (o.restarts > 1) s += " over " + std::to_string(o.restarts) + " restarts";
  s += ")";
  if (o.local) s += ", then " + o.local->algorithm + " local polish (" + std::to_string(o.local->max_evaluations) + ")";
  return s;
}

long NloptEvaluationBudget(const TuningOptions& tuning) {
  const OptimizerOptions& o = tuning.optimizer;
  const long per_start = std::max<long>(1, o.max_evaluations / o.restarts);
  return per_start * o.restarts + (o.local ? o.local->max_evaluations : 0);
}

namespace {

// The restarts' start points in unit coordinates: the given one, then
// restarts − 1 uniform ones from the seed.
std::vector<std::vector<double>> StartPoints(const OptimizerOptions& o, const std::vector<double>& initial_unit) {
  std::vector<std::vector<double>> starts{initial_unit};
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int r = 1; r < o.restarts; ++r) {
    std::vector<double> s(initial_unit.size());
    for (double& v : s) v = uniform(rng);
    starts.push_back(s);
  }
  return starts;
}

// Appends *records to *out, numbered on from out's last evaluation (1-based).
void AppendNumbered(std::vector<EvaluationRecord>* records, std::vector<EvaluationRecord>* out) {
  const long offset = static_cast<long>(out->size());
  for (std::size_t i = 0; i < records->size(); ++i) {
    (*records)[i].evaluation = offset + static_cast<long>(i) + 1;
    out->push_back(std::move((*records)[i]));
  }
}

}  // namespace

NloptRun MinimizeWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const ScalarProblem& problem,
                           const std::vector<double>& start_values, const TuneControl& control,
                           const std::string& label, std::vector<EvaluationRecord>* out,
                           const ProgressScope& scope, const RunExecutor* executor) {
  const OptimizerOptions& o = tuning.optimizer;
  const RunExecutor& on = executor ? *executor : evaluator.executor();
  ProgressTracker progress(control, problem, scope.done >= 0 ? scope.done : static_cast<long>(out->size()),
                           scope.budget > 0 ? scope.budget : static_cast<long>(out->size()) + NloptEvaluationBudget(tuning));
  const auto phase_name = [&](const std::string& phase) {
    return scope.phase.empty() ? phase : scope.phase + ", " + phase;
  };
  const std::vector<std::vector<double>> starts = StartPoints(o, evaluator.space().Units(start_values));
  const long per_start = std::max<long>(1, o.max_evaluations / o.restarts);
  std::vector<std::vector<EvaluationRecord>> per_restart(starts.size());
  std::vector<PhaseOutcome> outcomes(starts.size());
  const std::string subsidiary = o.local ? o.local->algorithm : "LN_BOBYQA";
  // The cost's gradient for a gradient algorithm (the spec reader checked that it has one).
  std::unique_ptr<GradientEvaluator> gradient;
  if (IsNloptGradientAlgorithm(o.algorithm)) {
    if (!problem.objective_gradient) throw std::invalid_argument(o.algorithm + ": this problem has no gradient");
    gradient = std::make_unique<GradientEvaluator>(evaluator);
  }
  const auto restart = [&](int r, const RunExecutor& restart_executor) {
    try {
      const std::string phase = starts.size() > 1 ? "restart " + std::to_string(r) : std::string("main");
      const std::string shown = starts.size() > 1
                                    ? "restart " + std::to_string(r + 1) + " of " + std::to_string(starts.size())
                                    : std::string("main");
      outcomes[r] = RunNloptPhase(evaluator, gradient.get(), restart_executor, tuning, problem, o.algorithm, subsidiary,
                                  per_start,
                                  starts[r], o.seed + r, control, &progress, phase_name(shown),
                                  label + "/" + phase + "/", &per_restart[r]);
    } catch (const std::exception& e) {
      outcomes[r].reason = std::string("failure: ") + e.what();
    }
  };
  // Randomised algorithms share NLopt's global generator: their restarts run in turn.
  const int jobs = static_cast<int>(starts.size());
  if (jobs > 1 && !NloptIsRandomised(o.algorithm)) {
    on.RunJobs(jobs, restart);
  } else {
    for (int r = 0; r < jobs; ++r) restart(r, on);
  }
  std::vector<EvaluationRecord> records;
  NloptRun run;
  run.phases = json::array();
  for (std::size_t r = 0; r < starts.size(); ++r) {
    run.phases.push_back({{"phase", starts.size() > 1 ? "restart " + std::to_string(r) : std::string("main")},
                          {"algorithm", o.algorithm},
                          {"evaluations", per_restart[r].size()},
                          {"reason", outcomes[r].reason}});
    for (EvaluationRecord& rec : per_restart[r]) records.push_back(std::move(rec));
  }
  run.reason = outcomes.back().reason;
  run.message = o.algorithm + ": " + outcomes.front().reason;
  const bool interrupted = control.stop && control.stop->load();
  if (o.local && !interrupted && !records.empty()) {
    const EvaluationRecord* best = BestOf(problem, records);
    const std::vector<double> start = evaluator.space().Units(best->values);
    std::vector<EvaluationRecord> local_records;
    const PhaseOutcome local = RunNloptPhase(evaluator, nullptr, on, tuning, problem, o.local->algorithm, "LN_BOBYQA",
                                             o.local->max_evaluations, start, o.seed, control, &progress,
                                             phase_name("local polish"), label + "/local/", &local_records);
    run.phases.push_back({{"phase", "local"},
                          {"algorithm", o.local->algorithm},
                          {"evaluations", local_records.size()},
                          {"reason", local.reason}});
    for (EvaluationRecord& rec : local_records) records.push_back(std::move(rec));
    run.reason = local.reason;
    run.message += "; local " + o.local->algorithm + ": " + local.reason;
  }
  if (interrupted) run.reason = "interrupted";
  AppendNumbered(&records, out);
  return run;
}

void TuneWithNlopt(const Evaluator& evaluator, const TuningOptions& tuning, const TuneControl& control,
                   TuningResult* result) {
  const NloptRun run = MinimizeWithNlopt(evaluator, tuning, TuningProblem(tuning), evaluator.space().InitialValues(),
                                         control, "tune", &result->history);
  result->summary.termination_reason = run.reason;
  result->summary.message = run.message;
  result->summary.details["phases"] = run.phases;
}

}  // namespace scaratune
