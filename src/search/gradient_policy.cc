// The rule for a tuning cost with a gradient (gradient.h), shared by the
// search check (study_check.h: an NLopt gradient algorithm is an error at the
// field that has none) and GradientEvaluator.
#include <algorithm>

#include "scaratune/search/gradient.h"

namespace scaratune {

std::optional<std::pair<std::string, std::string>> WhyNotDifferentiable(const Study& study,
                                                                         const TuningOptions& tuning) {
  if (tuning.parameters.size() > kMaxGradientParameters) {
    return std::make_pair(std::string("/tuning/parameters"),
                          "a gradient takes at most " + std::to_string(kMaxGradientParameters) + " parameters, got " +
                              std::to_string(tuning.parameters.size()));
  }
  for (std::size_t i = 0; i < tuning.parameters.size(); ++i) {
    const std::string& path = tuning.parameters[i].path;
    const std::string at = "/tuning/parameters/" + std::to_string(i) + "/path";
    const auto controller = ControllerPointer(path, study.controllers.size());
    ControllerParams<double> probe;
    if (controller) probe = study.controllers[controller->first].params;
    if (!controller || !SetControllerGain(controller->second, 1.0, &probe)) {
      return std::make_pair(at, "a gradient is taken through controller gains only (k1, k2, KP, KD, a, T_C), not \"" +
                                    path + "\"");
    }
  }
  using Terms = std::pair<const std::vector<MetricTerm>*, const char*>;
  for (const auto& [terms, name] : {Terms{&tuning.objective, "objective"}, Terms{&tuning.constraints, "constraints"}}) {
    for (std::size_t k = 0; k < terms->size(); ++k) {
      const MetricTerm& term = (*terms)[k];
      const std::string at = "/tuning/" + std::string(name) + "/" + std::to_string(k);
      if (term.over_uncertainty) {
        return std::make_pair(at + "/over", std::string("a term over the uncertainty set has no gradient yet"));
      }
      for (std::size_t s : term.scenarios) {
        const std::string why = WhyNoGradient(term.metric, study.scenarios[s].reference.type);
        if (!why.empty()) return std::make_pair(at + "/metric", why + " (scenario " + study.scenarios[s].name + ")");
      }
    }
  }
  return std::nullopt;
}

}  // namespace scaratune
