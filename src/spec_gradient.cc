// The rule for a tuning cost with a gradient (gradient.h), shared by the
// spec reader (an NLopt gradient algorithm is an error at the field that has
// none) and GradientEvaluator.
#include <algorithm>

#include "scaratune/spec.h"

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
    const std::string prefix = "/controllers/";
    const std::size_t slash = path.find('/', prefix.size());
    bool gain = path.rfind(prefix, 0) == 0 && slash != std::string::npos;
    if (gain) {
      const std::string digits = path.substr(prefix.size(), slash - prefix.size());
      gain = !digits.empty() && digits.size() <= 6 && digits.find_first_not_of("0123456789") == std::string::npos &&
             std::stoul(digits) < study.controllers.size();
      if (gain) {
        ControllerParams<double> probe = study.controllers[std::stoul(digits)].params;
        gain = SetControllerGain(path.substr(slash), 1.0, &probe);
      }
    }
    if (!gain) {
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
