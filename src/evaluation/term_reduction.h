// A cost term's value from its metrics (cost.h: reduced over joints, then
// aggregated over scenarios), on T = double for the cost and on a Jet for its
// gradient (gradient.h): one rule, two scalar types.
#pragma once

#include <cmath>
#include <optional>

#include "scaratune/core/scalar.h"
#include "scaratune/study/spec.h"

namespace scaratune::internal {

// The larger of two metric values, or a non-finite one if either is: std::max
// drops a NaN (std::max(3.0, NaN) is 3) and a −inf, which must instead reach
// CostFromRuns' finiteness check and fail the candidate as non_finite. Among
// Jets, the parts are those of the larger value (of the first at a tie).
template <typename T>
T Worse(const T& a, const T& b) {
  if (!std::isfinite(Value(a))) return a;
  if (!std::isfinite(Value(b))) return b;
  return Value(b) > Value(a) ? b : a;
}

// `metric(scenario, controller, joint)` gives std::optional<std::optional<T>>:
// no value if the run is missing (the term has none), a null one if the
// metric is null there (the term's penalty stands in; *penalised is set).
template <typename T, typename MetricOf>
std::optional<T> ReduceTerm(const MetricTerm& term, const MetricOf& metric, bool* penalised = nullptr) {
  const MetricField<double>* field = FindMetric(term.metric);
  const bool of_run = field && !field->per_joint();  // one value per run: its "sum of joints" is that value
  T aggregate = T(0.0);
  for (std::size_t k = 0; k < term.scenarios.size(); ++k) {
    bool missing = false;
    const auto joint_value = [&](int j) {
      const std::optional<std::optional<T>> v = metric(term.scenarios[k], term.controller, j);
      if (!v) {
        missing = true;
        return T(0.0);
      }
      if (!*v && penalised) *penalised = true;
      return *v ? **v : T(term.penalty);
    };
    T v = T(0.0);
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
        v = of_run ? joint_value(0) : T(joint_value(0) + joint_value(1));
        break;
    }
    if (missing) return std::nullopt;
    if (term.aggregate == Aggregate::kWorst) {
      aggregate = k == 0 ? v : Worse(aggregate, v);
    } else {
      aggregate += v / static_cast<double>(term.scenarios.size());
    }
  }
  return aggregate;
}

}  // namespace scaratune::internal
