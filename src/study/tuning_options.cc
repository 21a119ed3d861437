#include "scaratune/study/tuning_options.h"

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

}  // namespace scaratune
