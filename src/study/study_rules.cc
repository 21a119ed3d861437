// The rules across a study's blocks (study_rules.h) and Study::IsValid,
// which walks every block's IsValid and these rules in the order the reader
// applies them.
#include "study/study_rules.h"

#include <cmath>
#include <functional>

#include "core/json_reader.h"
#include "study/spec_blocks.h"
#include "scaratune/metrics/metrics.h"

namespace scaratune {

using nlohmann::json;

namespace {

// The metric table's flags (metrics.h).
bool IsStepMetric(const std::string& metric) {
  const MetricField<double>* field = FindMetric(metric);
  return field && field->step_only();
}

bool IsDisturbanceMetric(const std::string& metric) {
  const MetricField<double>* field = FindMetric(metric);
  return field && field->disturbance_only();
}

// A JSON pointer parsed, or false for a malformed one.
bool ParsePointer(const std::string& path, json::json_pointer* pointer) {
  try {
    *pointer = json::json_pointer(path);
  } catch (const json::exception&) {
    return false;
  }
  return true;
}

// doc[pointer] if present (an array index beyond std::size_t is absent).
const json* FindAt(const json& doc, const json::json_pointer& pointer) {
  try {
    if (doc.contains(pointer)) return &doc.at(pointer);
  } catch (const json::exception&) {
    // "/scenarios/99999999999999999999"
  }
  return nullptr;
}

bool NameRule(const std::string& name, const OptionsCheck& check) {
  return IsValidName(name) || check.ExpectedString("name", kNameRule, name);
}

}  // namespace

bool SimulationLimitRules(const SimulationOptions& simulation, const OptionsCheck& check) {
  if (simulation.duration / simulation.output_step > 1e7) {
    return check.Fail("output_step", "output_step " + ShownNumber(simulation.output_step) + " gives more than 1e7 output rows");
  }
  const IntegratorOptions& in = simulation.integrator;
  if (in.type == IntegratorType::kRk4 && simulation.duration / in.rk4_step > 1e8) {
    return check.Fail("step", "step " + ShownNumber(in.rk4_step) + " gives more than 1e8 steps");
  }
  return true;
}

bool ScenarioRules(const ScenarioOptions& scenario, const std::vector<ScenarioOptions>& scenarios, std::size_t earlier,
                   const SimulationOptions& simulation, const OptionsCheck& check) {
  for (std::size_t i = 0; i < scenario.disturbances.size(); ++i) {
    const double start = scenario.disturbances[i].start;
    if (start >= simulation.duration) {
      return check.Fail("disturbances/" + std::to_string(i) + "/start", "start " + ShownNumber(start) +
                                                                             " is not before the end of the run " +
                                                                             ShownNumber(simulation.duration));
    }
  }
  const std::optional<double>& ts = scenario.actuator.sample_time;
  if (ts && simulation.duration / *ts > 1e7) {
    return check.Fail("sample_time", "sample_time " + ShownNumber(*ts) + " gives more than 1e7 samples");
  }
  if (!NameRule(scenario.name, check)) return false;
  for (std::size_t i = 0; i < earlier; ++i) {
    if (scenarios[i].name == scenario.name) return check.Fail("name", "duplicate scenario name \"" + scenario.name + "\"");
  }
  return true;
}

bool ControllerRules(const ControllerSpec& controller, const std::vector<ControllerSpec>& controllers,
                     std::size_t earlier, const OptionsCheck& check) {
  if (!NameRule(controller.name, check)) return false;
  for (std::size_t i = 0; i < earlier; ++i) {
    if (controllers[i].name == controller.name) {
      return check.Fail("name", "duplicate controller name \"" + controller.name + "\" (give each controller a \"name\")");
    }
  }
  return true;
}

json ScenarioPlants(const Study& study) {
  json plants = json::object();
  for (std::size_t i = 0; i < study.scenarios.size(); ++i) {
    plants["scenarios"][i]["plant"] = PlantJson(study.scenarios[i].plant);
  }
  return plants;
}

namespace {

// The first token of a pointer ("plant" of "/plant/inertia_scale").
std::string TopToken(const std::string& path) {
  return path.empty() ? std::string() : path.substr(1, path.find('/', 1) - 1);
}

}  // namespace

const json* UncertainTarget(const json& resolved, const json& plants, const std::string& path) {
  json::json_pointer pointer;
  const std::string top = TopToken(path);
  if (!ParsePointer(path, &pointer) || (top != "plant" && top != "scenarios")) return nullptr;
  const json* target = FindAt(resolved, pointer);
  if (!target) target = FindAt(plants, pointer);
  return target && target->is_number() ? target : nullptr;
}

bool UncertainPathRules(const UncertainParameter& parameter, const json& resolved, const json& plants,
                        const OptionsCheck& check) {
  const std::string& path = parameter.path;
  json::json_pointer pointer;
  if (!ParsePointer(path, &pointer)) {
    return check.ExpectedString("path", "a JSON pointer (RFC 6901) such as \"/plant/inertia_scale\"", path);
  }
  if (TopToken(path) == "controllers") {
    return check.Fail("path", "\"" + path + "\" points into the controllers: gains cannot be uncertain (they are what is tuned)");
  }
  if (!UncertainTarget(resolved, plants, path)) {
    return check.ExpectedString("path", "a pointer to a numeric plant, scenario or sensor field of the study", path);
  }
  const std::string last = path.substr(path.find_last_of('/') + 1);
  if (last == "joint" || last == "delay" || last == "seed") {
    return check.Fail("path", "\"" + path + "\" is an integer field; only real-valued fields can be uncertain");
  }
  return true;
}

const json* ParameterTarget(const json& resolved, const std::string& path) {
  json::json_pointer pointer;
  if (path.empty() || !ParsePointer(path, &pointer)) return nullptr;
  const json* target = FindAt(resolved, pointer);
  return target && target->is_number() ? target : nullptr;
}

bool ParameterPathRules(const ParameterOptions& parameter, const json& resolved, const Study& study,
                        const OptionsCheck& check) {
  const std::string& path = parameter.path;
  json::json_pointer pointer;
  if (!ParsePointer(path, &pointer)) {
    return check.ExpectedString("path", "a JSON pointer (RFC 6901) such as \"/controllers/0/T_C\"", path);
  }
  if (!ParameterTarget(resolved, path)) {
    const std::string near = NearestNumericPointer(resolved, path);
    return check.ExpectedString("path",
                                "a pointer to a numeric field of the study (with defaults filled in; `scaratune "
                                "resolve` prints it)" +
                                    (near.empty() ? std::string() : "; did you mean \"" + near + "\"?"),
                                path);
  }
  for (std::size_t k = 0; study.uncertainty && k < study.uncertainty->parameters.size(); ++k) {
    if (study.uncertainty->parameters[k].path == path) {
      return check.Fail("path", "\"" + path + "\" is uncertain (/uncertainty/parameters/" + std::to_string(k) +
                                    "); a tuned parameter cannot be");
    }
  }
  return true;
}

bool TermRules(const MetricTerm& term, const Study& study, const OptionsCheck& check) {
  if (term.over_uncertainty && !study.uncertainty) {
    return check.Fail("over", "a term over the uncertainty set needs the study's \"uncertainty\" block");
  }
  for (std::size_t s : term.scenarios) {
    if (s >= study.scenarios.size()) {
      return check.Fail("scenario", "scenario index " + std::to_string(s) + " is out of range: the study has " +
                                        std::to_string(study.scenarios.size()) + " scenarios");
    }
  }
  if (term.controller >= study.controllers.size()) {
    return check.Fail("controller", "controller index " + std::to_string(term.controller) +
                                        " is out of range: the study has " + std::to_string(study.controllers.size()) +
                                        " controllers");
  }
  // Metrics that exist only for some scenarios.
  if (term.statistic == SampleStatistic::kFailureRate) return true;
  for (std::size_t s : term.scenarios) {
    const ScenarioOptions& sc = study.scenarios[s];
    if (IsStepMetric(term.metric)) {
      if (sc.reference.type != ReferenceType::kStep) {
        return check.Fail("metric", term.metric + " is defined for step references only; scenario \"" + sc.name +
                                        "\" is not one");
      }
      for (int j = 0; j < 2; ++j) {
        const bool used = term.joint == JointSelector::kMax || term.joint == JointSelector::kSum ||
                          (term.joint == JointSelector::kJoint1 && j == 0) ||
                          (term.joint == JointSelector::kJoint2 && j == 1);
        if (used && sc.reference.target[j] == sc.initial_state[j]) {
          return check.Fail("joint", term.metric + " is undefined for joint " + std::to_string(j + 1) +
                                         " of scenario \"" + sc.name + "\": its step size is 0");
        }
      }
    }
    if (IsDisturbanceMetric(term.metric) && sc.disturbances.empty()) {
      return check.Fail("metric", term.metric + " needs a disturbance; scenario \"" + sc.name + "\" has none");
    }
  }
  return true;
}

namespace {

// What the Ceres backend (search/ceres_backend.h) needs of a tuning block.
bool CeresRules(const TuningOptions& tuning, const Study& study, const OptionsCheck& check) {
  const OptimizerOptions& o = tuning.optimizer;
  if (study.simulation.duration / o.sample_step > 1e6) {
    return check.Fail("optimizer/sample_step",
                      "sample_step " + ShownNumber(o.sample_step) + " gives more than 1e6 residual samples");
  }
  if (!tuning.constraints.empty()) return check.Fail("constraints", "the Ceres backend takes bounds only, no constraints");
  for (std::size_t i = 0; i < tuning.objective.size(); ++i) {
    if (tuning.objective[i].over_uncertainty) {
      return check.Fail("objective/" + std::to_string(i) + "/over",
                        "the Ceres backend fits residuals of the nominal plant; a term over the uncertainty set needs "
                        "\"library\": \"nlopt\" or \"pagmo\"");
    }
  }
  if (o.residual_scenarios.empty()) {
    return check.Fail("optimizer/scenario", "the Ceres backend needs the scenarios of its residuals");
  }
  for (std::size_t s : o.residual_scenarios) {
    if (s >= study.scenarios.size()) {
      return check.Fail("optimizer/scenario", "scenario index " + std::to_string(s) + " is out of range: the study has " +
                                                  std::to_string(study.scenarios.size()) + " scenarios");
    }
  }
  if (o.residual_controller >= study.controllers.size()) {
    return check.Fail("optimizer/controller", "controller index " + std::to_string(o.residual_controller) +
                                                  " is out of range: the study has " +
                                                  std::to_string(study.controllers.size()) + " controllers");
  }
  const std::string prefix = "/controllers/" + std::to_string(o.residual_controller) + "/";
  for (std::size_t i = 0; i < tuning.parameters.size(); ++i) {
    const std::string& path = tuning.parameters[i].path;
    ControllerParams<double> probe = study.controllers[o.residual_controller].params;
    if (path.rfind(prefix, 0) != 0 || !SetControllerGain(path.substr(prefix.size() - 1), 1.0, &probe)) {
      return check.Fail("parameters/" + std::to_string(i) + "/path",
                        "the Ceres backend differentiates controller gains only (k1, k2, KP, KD, a, T_C): expected a "
                        "gain under \"" + prefix + "\", got \"" + path + "\"");
    }
  }
  return true;
}

}  // namespace

bool TuningRules(const TuningOptions& tuning, const Study& study, bool pareto, const OptionsCheck& check) {
  if (!pareto && tuning.objective.empty()) return check.Fail("objective", "expected a non-empty array of objective terms");
  return tuning.optimizer.library != OptimizerLibrary::kCeres || CeresRules(tuning, study, check);
}

bool ParetoRules(const ParetoOptions& pareto, const Study& study, const OptionsCheck& check) {
  if (!study.tuning) {
    return check.Fail("tuning", "missing; a pareto study takes its parameters and optimizer from \"tuning\"");
  }
  const bool population_method =
      pareto.method != ParetoMethod::kEpsilonConstraint && pareto.method != ParetoMethod::kWeightedSum;
  const OptimizerLibrary library = study.tuning->optimizer.library;
  if (population_method && library != OptimizerLibrary::kPagmo) {
    return check.Fail("tuning/optimizer/library", std::string("the pareto method \"") + ToString(pareto.method) +
                                                      "\" needs \"library\": \"pagmo\" (population, generations, seed)");
  }
  if (!population_method && library != OptimizerLibrary::kNlopt) {
    return check.Fail("tuning/optimizer/library",
                      std::string("the pareto method \"") + ToString(pareto.method) + "\" uses the NLopt backend");
  }
  return true;
}

bool PagmoStudyRules(const Study& study, const OptionsCheck& check) {
  if (!study.tuning || study.tuning->optimizer.library != OptimizerLibrary::kPagmo) return true;
  const PagmoAlgorithm algorithm = study.tuning->optimizer.pagmo.algorithm;
  const std::string name = ToString(algorithm);
  if (study.pareto) {
    PagmoAlgorithm method;
    if (!FromString(ToString(study.pareto->method), &method) || !IsMultiObjective(method)) {
      return check.Fail("pareto/method", "with \"library\": \"pagmo\" the method is a pagmo algorithm: one of " +
                                             PagmoAlgorithmList(true));
    }
    if (method != algorithm) {
      return check.Fail("tuning/optimizer/algorithm", std::string("the pareto method is \"") + ToString(method) +
                                                          "\"; leave \"algorithm\" out or give the same name");
    }
  } else if (IsMultiObjective(algorithm)) {
    return check.Fail("tuning/optimizer/algorithm", name +
                                                        " is multi-objective: use it as the pareto block's \"method\"; "
                                                        "for tune use one of " +
                                                        PagmoAlgorithmList(false));
  }
  // pagmo's own verdict on the algorithm (a dry run) is the backend's: search/study_check.h.
  return true;
}

bool LogOptions::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (!(rate > 0.0) || !std::isfinite(rate)) return check.Expected("rate", "a positive number of samples per second", rate);
  return true;
}

bool LogRules(const LogOptions& log, const std::vector<ScenarioOptions>& scenarios, const OptionsCheck& check) {
  for (const ScenarioOptions& s : scenarios) {
    if (!s.sensor || !s.actuator.sample_time) continue;
    const double ts = *s.actuator.sample_time;
    const double m = 1.0 / (log.rate * ts);  // sensor instants per log sample
    if (m < 1.0 - 1e-9 || std::abs(m - std::round(m)) > 1e-9 * m) {
      return check.Fail("rate", "scenario \"" + s.name + "\" has a sensor read every sample_time " + ShownNumber(ts) +
                                    " s: the log records its readings, so 1/rate must be a whole number of them",
                        log.rate);
    }
  }
  return true;
}

namespace {

// `rule` (a function of an OptionsCheck) with its field under `prefix`.
bool Within(const OptionsCheck& check, const std::string& prefix, const std::function<bool(const OptionsCheck&)>& rule) {
  std::string error, field;
  if (rule(OptionsCheck(&error, &field))) return true;
  return check.Fail(JoinPath(prefix, field), OptionsRule(error, field));
}

std::string Indexed(const char* list, std::size_t i) { return std::string(list) + "/" + std::to_string(i); }

// The steps of Study::IsValid, block by block.
bool ScenarioBlocks(const Study& s, const OptionsCheck& check) {
  if (s.scenarios.empty()) return check.Fail("scenarios", "expected a non-empty array of scenarios");
  for (std::size_t i = 0; i < s.scenarios.size(); ++i) {
    const std::string at = Indexed("scenarios", i);
    if (!check.Nested(at, s.scenarios[i]) ||
        !Within(check, at, [&](const OptionsCheck& c) { return ScenarioRules(s.scenarios[i], s.scenarios, i, s.simulation, c); })) {
      return false;
    }
  }
  return true;
}

bool ControllerBlocks(const Study& s, const OptionsCheck& check) {
  if (s.controllers.empty()) return check.Fail("controllers", "expected a non-empty array of controllers");
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    if (!Within(check, Indexed("controllers", i),
                [&](const OptionsCheck& c) { return ControllerRules(s.controllers[i], s.controllers, i, c); })) {
      return false;
    }
  }
  return true;
}

bool UncertaintyBlock(const Study& s, const json& resolved, const OptionsCheck& check) {
  const json plants = ScenarioPlants(s);
  const std::vector<UncertainParameter>& parameters = s.uncertainty->parameters;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (!Within(check, "uncertainty/" + Indexed("parameters", i),
                [&](const OptionsCheck& c) { return UncertainPathRules(parameters[i], resolved, plants, c); })) {
      return false;
    }
  }
  return check.Nested("uncertainty", *s.uncertainty);
}

bool TermsRules(const Study& s, const std::vector<MetricTerm>& terms, const std::string& prefix,
                const OptionsCheck& check) {
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (!Within(check, prefix + "/" + std::to_string(i), [&](const OptionsCheck& c) { return TermRules(terms[i], s, c); })) {
      return false;
    }
  }
  return true;
}

bool TuningBlock(const Study& s, const json& resolved, const OptionsCheck& check) {
  const TuningOptions& t = *s.tuning;
  for (std::size_t i = 0; i < t.parameters.size(); ++i) {
    if (!Within(check, "tuning/" + Indexed("parameters", i),
                [&](const OptionsCheck& c) { return ParameterPathRules(t.parameters[i], resolved, s, c); })) {
      return false;
    }
  }
  return check.Nested("tuning", t) && TermsRules(s, t.objective, "tuning/objective", check) &&
         TermsRules(s, t.constraints, "tuning/constraints", check) &&
         Within(check, "tuning", [&](const OptionsCheck& c) { return TuningRules(t, s, s.pareto.has_value(), c); });
}

bool ParetoBlock(const Study& s, const OptionsCheck& check) {
  return check.Nested("pareto", *s.pareto) && TermsRules(s, s.pareto->objectives, "pareto/objectives", check) &&
         ParetoRules(*s.pareto, s, check);
}

}  // namespace

bool Study::IsValid(std::string* error, std::string* field) const {
  const OptionsCheck check(error, field);
  if (version != 1) return check.ExpectedInteger("version", 1, 1, version);
  if (!NameRule(name, check)) return false;
  if (!check.Nested("plant", plant) || !check.Nested("simulation", simulation) ||
      !Within(check, "simulation", [&](const OptionsCheck& c) { return SimulationLimitRules(simulation, c); }) ||
      !check.Nested("metrics", metrics) || !ScenarioBlocks(*this, check) || !ControllerBlocks(*this, check)) {
    return false;
  }
  if (uncertainty || tuning) {
    const json resolved = ResolvedJson(*this);
    if (uncertainty && !UncertaintyBlock(*this, resolved, check)) return false;
    if (tuning && !TuningBlock(*this, resolved, check)) return false;
  }
  if (pareto && !ParetoBlock(*this, check)) return false;
  if (log && (!check.Nested("log", *log) ||
              !Within(check, "log", [&](const OptionsCheck& c) { return LogRules(*log, scenarios, c); }))) {
    return false;
  }
  if (identification && !check.Nested("identification", *identification)) return false;
  return PagmoStudyRules(*this, check);
}

void CheckStudy(const Study& study) {
  std::string error, field;
  if (!study.IsValid(&error, &field)) throw SpecError(study.file, "/" + field, OptionsRule(error, field));
}

}  // namespace scaratune
