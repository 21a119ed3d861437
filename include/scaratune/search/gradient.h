// Exact gradients of a study's tuning cost: the candidate's runs simulated on
// ceres::Jet, whose parts are the forward sensitivities ∂x/∂p of the discrete
// solution (simulator.h), the metrics of metrics.h on those Jets, and the
// cost's own reduction (cost.h: joints, scenarios, weight and scale) on Jets
// too. The values are those of the double runs bit for bit, so the result is
// Evaluator::Evaluate's with CostResult::gradient set. Derivatives are taken
// in the unit cube of the parameters (parameters.h): ∂/∂u = ∂/∂value ·
// dvalue/du, (upper − lower) on a linear scale, value · ln(upper/lower) on a
// log one.
//
// A study's cost has a gradient when every parameter is a controller gain
// (k1, k2, KP, KD, a, T_C), there are at most kMaxGradientParameters, no term
// is over the uncertainty set, and every term's metric has one on its
// scenarios' references (WhyNoGradient; WhyNotDifferentiable below
// applies these rules). At a point where it is not differentiable (a failed
// or rejected candidate, a null metric that takes its penalty, a peak torque
// at the torque limit) the parts are zeros and gradient->not_differentiable
// says why; a tie between two joints under "max" or two scenarios under
// "worst" takes the parts of the first. An event that moves with the gains
// (a β re-trigger, a hold sample meeting the limit) can make the cost jump:
// no derivative sees that.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/journal.h"

namespace scaratune {

// At most this many parameters in a study whose cost has a gradient (gradient.h).
constexpr std::size_t kMaxGradientParameters = 12;

// Where and why the tuning cost of `study` (with tuning block `tuning`) has no
// gradient: {JSON pointer, reason}; nullopt if it has one (gradient.h).
std::optional<std::pair<std::string, std::string>> WhyNotDifferentiable(const Study& study,
                                                                         const TuningOptions& tuning);

class GradientEvaluator {
 public:
  // Throws std::invalid_argument if the cost has no gradient (WhyNotDifferentiable).
  explicit GradientEvaluator(const Evaluator& evaluator);

  // Evaluator::Evaluate(values) with result.gradient set. The candidate's
  // runs are jobs of `executor` (RunExecutor::RunJobs; null: the evaluator's),
  // so several run side by side on its threads (under MPI, on rank 0's).
  CostResult Evaluate(const std::vector<double>& values, const RunExecutor* executor = nullptr) const;
  const Evaluator& evaluator() const { return evaluator_; }

 private:
  template <int N>
  CostResult EvaluateOn(const std::vector<double>& values, const RunExecutor& executor) const;
  // The failed or rejected result, with zero parts saying why.
  CostResult WithoutGradient(CostResult result, const std::string& why) const;

  const Evaluator& evaluator_;
  std::vector<std::pair<std::size_t, std::size_t>> runs_;  // (scenario, controller) the terms need
  std::vector<std::size_t> controller_;                    // of each parameter
  std::vector<std::string> relative_;                      // each parameter's pointer below its controller
};

// JournaledEvaluate for gradient evaluations: a stored result is used only if
// it holds its gradient.
CostResult JournaledEvaluateGradient(const GradientEvaluator& gradient, Journal* journal, const std::string& key,
                                     const std::vector<double>& values, const RunExecutor* executor = nullptr);

}  // namespace scaratune
