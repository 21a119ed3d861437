#include "scaratune/study/tuning_options.h"

#include <cmath>

#include "core/options_check.h"
#include "scaratune/metrics/metrics.h"

namespace scaratune {

const char* ToString(ParameterScale scale) { return scale == ParameterScale::kLog ? "log" : "linear"; }

bool FromString(const std::string& name, ParameterScale* scale) {
  if (name == "linear") {
    *scale = ParameterScale::kLinear;
  } else if (name == "log") {
    *scale = ParameterScale::kLog;
  } else {
    return false;
  }
  return true;
}

const char* ToString(ParetoMethod method) {
  switch (method) {
    case ParetoMethod::kWeightedSum:
      return "weighted_sum";
    case ParetoMethod::kNsga2:
      return "nsga2";
    case ParetoMethod::kMoead:
      return "moead";
    case ParetoMethod::kNspso:
      return "nspso";
    case ParetoMethod::kEpsilonConstraint:
      break;
  }
  return "epsilon_constraint";
}

bool FromString(const std::string& name, ParetoMethod* method) {
  for (ParetoMethod m : {ParetoMethod::kEpsilonConstraint, ParetoMethod::kWeightedSum, ParetoMethod::kNsga2,
                         ParetoMethod::kMoead, ParetoMethod::kNspso}) {
    if (name == ToString(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

const char* ToString(Aggregate aggregate) { return aggregate == Aggregate::kWorst ? "worst" : "mean"; }

bool FromString(const std::string& name, Aggregate* aggregate) {
  if (name == "mean") {
    *aggregate = Aggregate::kMean;
  } else if (name == "worst") {
    *aggregate = Aggregate::kWorst;
  } else {
    return false;
  }
  return true;
}

const char* ToString(SampleStatistic statistic) {
  switch (statistic) {
    case SampleStatistic::kWorst:
      return "worst";
    case SampleStatistic::kQuantile:
      return "quantile";
    case SampleStatistic::kCvar:
      return "cvar";
    case SampleStatistic::kFailureRate:
      return "failure_rate";
    case SampleStatistic::kMean:
      break;
  }
  return "mean";
}

bool FromString(const std::string& name, SampleStatistic* statistic) {
  for (SampleStatistic s : {SampleStatistic::kMean, SampleStatistic::kWorst, SampleStatistic::kQuantile,
                            SampleStatistic::kCvar, SampleStatistic::kFailureRate}) {
    if (name == ToString(s)) {
      *statistic = s;
      return true;
    }
  }
  return false;
}

namespace {

bool FiniteOrFail(const OptionsCheck& check, const char* name, double v) {
  return std::isfinite(v) || check.Expected(name, "a finite number", v);
}

}  // namespace

bool ParameterOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!FiniteOrFail(check, "lower", lower) || !FiniteOrFail(check, "upper", upper)) return false;
  if (!(upper > lower)) {
    return check.Fail("upper", "upper " + ShownNumber(upper) + " must exceed lower " + ShownNumber(lower) +
                                   " (empty or inverted bounds)");
  }
  if (scale == ParameterScale::kLog && !(lower > 0.0)) return check.Fail("lower", "a log-scale parameter needs lower > 0", lower);
  if (!(initial >= lower && initial <= upper)) {
    return check.Fail("path", "initial value " + ShownNumber(initial) + " at \"" + path + "\" is outside [" +
                                  ShownNumber(lower) + ", " + ShownNumber(upper) + "]");
  }
  return true;
}

bool MetricTerm::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  // "over", "statistic" and "q" first, as a study file's term is read.
  if (statistic != SampleStatistic::kMean && !over_uncertainty) {
    return check.Fail("statistic", "a statistic needs \"over\": \"uncertainty\"");
  }
  if (statistic == SampleStatistic::kQuantile && !(q >= 0.0 && q <= 1.0)) return check.Expected("q", "a level in [0, 1]", q);
  // CVaR at q = 1 has no tail left to average.
  if (statistic == SampleStatistic::kCvar && !(q >= 0.0 && q < 1.0)) return check.Expected("q", "a level in [0, 1)", q);
  if (statistic == SampleStatistic::kFailureRate) {
    if (!metric.empty()) {
      return check.Fail("metric", "a failure_rate term counts the samples whose runs fail; it takes no metric");
    }
  } else if (!IsMetricName(metric)) {
    return check.ExpectedString("metric", "one of " + MetricNameList(), metric);
  }
  if (scenarios.empty()) return check.Fail("scenario", "a term needs a scenario: name one, a list, or \"all\"");
  if (!(weight >= 0.0) || !std::isfinite(weight)) return check.Expected("weight", "a non-negative number", weight);
  if (!(scale > 0.0) || !std::isfinite(scale)) return check.Expected("scale", "a positive number", scale);
  if (!(penalty >= 0.0) || !std::isfinite(penalty)) return check.Expected("penalty", "a non-negative number", penalty);
  if (max && !std::isfinite(*max)) return check.Expected("max", "a finite number", *max);
  if (min && !std::isfinite(*min)) return check.Expected("min", "a finite number", *min);
  if (max && min && *min > *max) return check.Fail("min", "min " + ShownNumber(*min) + " exceeds max " + ShownNumber(*max));
  return true;
}

bool NloptLocalOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!kMaxEvaluationsRange.Contains(max_evaluations)) {
    return check.ExpectedInteger("max_evaluations", kMaxEvaluationsRange.lo, kMaxEvaluationsRange.hi, max_evaluations);
  }
  return true;
}

bool OptimizerOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  const auto non_negative = [&](const char* name, double v, const char* what) {
    return (v >= 0.0 && std::isfinite(v)) || check.Expected(name, what, v);
  };
  switch (library) {
    case OptimizerLibrary::kNlopt:
      if (!kMaxEvaluationsRange.Contains(max_evaluations)) {
        return check.ExpectedInteger("max_evaluations", kMaxEvaluationsRange.lo, kMaxEvaluationsRange.hi, max_evaluations);
      }
      // 0 is "not given" (no limit, test unused); a study file gives a positive value or none.
      if (!non_negative("max_time", max_time_s, "0 (no limit) or a positive number") ||
          !non_negative("xtol_rel", xtol_rel, "0 (unused) or a positive number") ||
          !non_negative("ftol_rel", ftol_rel, "0 (unused) or a positive number") ||
          !non_negative("ftol_abs", ftol_abs, "0 (unused) or a positive number")) {
        return false;
      }
      if (seed > static_cast<std::uint64_t>(kSeedRange.hi)) {
        return check.ExpectedInteger("seed", kSeedRange.lo, kSeedRange.hi, static_cast<long long>(seed));
      }
      if (!kRestartsRange.Contains(restarts)) {
        return check.ExpectedInteger("restarts", kRestartsRange.lo, kRestartsRange.hi, restarts);
      }
      return !local || check.Nested("local", *local);
    case OptimizerLibrary::kCeres:
      if (!kMaxIterationsRange.Contains(max_iterations)) {
        return check.ExpectedInteger("max_iterations", kMaxIterationsRange.lo, kMaxIterationsRange.hi, max_iterations);
      }
      if (!(sample_step > 0.0) || !std::isfinite(sample_step)) {
        return check.Expected("sample_step", "a positive number", sample_step);
      }
      // ceres::Solver::Options::IsValid: each tolerance at least 0 (0 turns the test off).
      return non_negative("torque_weight", torque_weight, "a non-negative number") &&
             non_negative("function_tolerance", function_tolerance, "a non-negative number") &&
             non_negative("gradient_tolerance", gradient_tolerance, "a non-negative number") &&
             non_negative("parameter_tolerance", parameter_tolerance, "a non-negative number");
    case OptimizerLibrary::kPagmo:
      return check.Nested("", pagmo);
  }
  return true;
}

bool ParetoOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (objectives.size() < 2 || objectives.size() > 3) {
    return check.FailInteger("objectives", "expected 2 or 3 objective terms", static_cast<long long>(objectives.size()));
  }
  for (std::size_t i = 0; i < objectives.size(); ++i) {
    if (!check.Nested("objectives/" + std::to_string(i), objectives[i])) return false;
  }
  if (!kParetoPointsRange.Contains(points)) {
    return check.ExpectedInteger("points", kParetoPointsRange.lo, kParetoPointsRange.hi, points);
  }
  if (reference_point) {
    if (reference_point->size() != objectives.size()) {
      return check.FailInteger("reference_point",
                               "expected an array of " + std::to_string(objectives.size()) + " numbers (one per objective)",
                               static_cast<long long>(reference_point->size()));
    }
    for (std::size_t i = 0; i < reference_point->size(); ++i) {
      if (!std::isfinite((*reference_point)[i])) {
        return check.Expected("reference_point/" + std::to_string(i), "a finite number", (*reference_point)[i]);
      }
    }
  }
  return true;
}

bool TuningOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!check.ParameterList("parameters", parameters, "parameters")) return false;
  for (std::size_t i = 0; i < objective.size(); ++i) {
    if (!check.Nested("objective/" + std::to_string(i), objective[i])) return false;
  }
  for (std::size_t i = 0; i < constraints.size(); ++i) {
    const std::string at = "constraints/" + std::to_string(i);
    if (!check.Nested(at, constraints[i])) return false;
    if (!constraints[i].max && !constraints[i].min) return check.Fail(at, "a constraint needs \"max\" or \"min\"");
  }
  if (!check.Nested("optimizer", optimizer)) return false;
  if (!kTuningThreadsRange.Contains(threads)) {
    return check.ExpectedInteger("threads", kTuningThreadsRange.lo, kTuningThreadsRange.hi, threads);
  }
  if (!(failure_cost > 0.0) || !std::isfinite(failure_cost)) {
    return check.Expected("failure_cost", "a positive number", failure_cost);
  }
  return true;
}

}  // namespace scaratune
