// The Ceres optimizer block (`"library": "ceres"`) of tuning.optimizer.
#include "study/spec_blocks.h"

namespace scaratune {

using nlohmann::json;

void ReadCeresOptimizer(const JsonReader& r, const json& j, const std::string& p, const Study& study,
                        OptimizerOptions* o) {
  r.CheckObject(j, p, {"library", "max_iterations", "residuals", "sample_step", "torque_weight", "scenario",
                       "controller", "function_tolerance", "gradient_tolerance", "parameter_tolerance"});
  if (JsonReader::Has(j, "residuals")) {
    const std::string kind = r.String(j["residuals"], p + "/residuals");
    if (kind != "samples" && kind != "quadrature") {
      r.Expected(p + "/residuals", j["residuals"], "\"samples\" or \"quadrature\"");
    }
    o->quadrature_residuals = kind == "quadrature";
  }
  if (JsonReader::Has(j, "max_iterations"))
    o->max_iterations = r.Integer(j["max_iterations"], p + "/max_iterations", kMaxIterationsRange);
  // Numbers here; their rules are OptimizerOptions::IsValid's, the residuals' count TuningRules' (study_rules.h).
  if (JsonReader::Has(j, "sample_step")) o->sample_step = r.Number(j["sample_step"], p + "/sample_step");
  if (JsonReader::Has(j, "torque_weight")) o->torque_weight = r.Number(j["torque_weight"], p + "/torque_weight");
  if (JsonReader::Has(j, "scenario")) {
    o->residual_scenarios = ReadScenarioSelection(r, j["scenario"], p + "/scenario", study);
  } else {
    for (std::size_t i = 0; i < study.scenarios.size(); ++i) o->residual_scenarios.push_back(i);
  }
  if (JsonReader::Has(j, "controller")) {
    const int c = j["controller"].is_string() ? ControllerIndex(study, j["controller"].get<std::string>()) : -1;
    if (c < 0) r.Expected(p + "/controller", j["controller"], "the name of a controller of this study");
    o->residual_controller = static_cast<std::size_t>(c);
  }
  for (const auto& [key, value] : {std::pair<const char*, double*>{"function_tolerance", &o->function_tolerance},
                                   {"gradient_tolerance", &o->gradient_tolerance},
                                   {"parameter_tolerance", &o->parameter_tolerance}}) {
    if (JsonReader::Has(j, key)) *value = r.Number(j[key], p + "/" + key);
  }
}

}  // namespace scaratune
