// The rules of a study that no options struct can judge alone (they involve
// two blocks, or the study document), and the study's limits on what a file
// may ask for, internal to the study layer. Study::IsValid walks them after
// each block's own IsValid; the readers call each where its block is read,
// so that every rule is written once. Each records the first rule broken in
// `check` (OptionsCheck, core/options_check.h), with the field's path below
// the pointer its comment names, and returns false.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "core/options_check.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// Below /simulation: at most 1e7 output rows and 1e8 rk4 steps per run.
bool SimulationLimitRules(const SimulationOptions& simulation, const OptionsCheck& check);

// Below /scenarios/<i>: disturbances start before the end of the run, at most
// 1e7 controller samples, a name usable in file names and not among those of
// the first `earlier` of `scenarios`.
// The log block against the scenarios: where a scenario has a sensor the log
// records its readings, so 1/rate must be a whole number of its sample_time;
// *field "rate".
bool LogRules(const LogOptions& log, const std::vector<ScenarioOptions>& scenarios, const OptionsCheck& check);

bool ScenarioRules(const ScenarioOptions& scenario, const std::vector<ScenarioOptions>& scenarios, std::size_t earlier,
                   const SimulationOptions& simulation, const OptionsCheck& check);

// Below /controllers/<i>: a name usable in file names, not among those of the
// first `earlier` of `controllers`.
bool ControllerRules(const ControllerSpec& controller, const std::vector<ControllerSpec>& controllers,
                     std::size_t earlier, const OptionsCheck& check);

// The plants of the study's scenarios as {"scenarios": [{"plant": ...}]}:
// where an uncertain parameter of a scenario's plant finds its nominal value
// when the scenario does not override it.
nlohmann::json ScenarioPlants(const Study& study);
// The number an uncertain parameter's path points to in `resolved`
// (ResolvedJson) or `plants` (ScenarioPlants); null if none.
const nlohmann::json* UncertainTarget(const nlohmann::json& resolved, const nlohmann::json& plants,
                                      const std::string& path);
// Below /uncertainty/parameters/<i>: a path to a real-valued plant, scenario
// or sensor field of the study.
bool UncertainPathRules(const UncertainParameter& parameter, const nlohmann::json& resolved,
                        const nlohmann::json& plants, const OptionsCheck& check);

// The number a tuning parameter's path points to in `resolved` (ResolvedJson); null if none.
const nlohmann::json* ParameterTarget(const nlohmann::json& resolved, const std::string& path);
// Below /tuning/parameters/<i>: a path to a numeric field of the study, not an
// uncertain one.
bool ParameterPathRules(const ParameterOptions& parameter, const nlohmann::json& resolved, const Study& study,
                        const OptionsCheck& check);

// Below the term's pointer: its scenarios and controller exist, a term over
// the uncertainty set has one to go over, and the scenarios have its metric
// (step metrics on steps of non-zero size, disturbance metrics where there is
// a disturbance).
bool TermRules(const MetricTerm& term, const Study& study, const OptionsCheck& check);

// Below /tuning: objective terms (unless `pareto`, whose objectives they are),
// and what the Ceres backend needs (bounds only, nominal terms, controller
// gains of the residuals' controller, at most 1e6 residual samples).
bool TuningRules(const TuningOptions& tuning, const Study& study, bool pareto, const OptionsCheck& check);

// Below /: a pareto block takes its parameters and optimizer from the tuning
// block, whose library fits the method.
bool ParetoRules(const ParetoOptions& pareto, const Study& study, const OptionsCheck& check);

// Below /: with "library": "pagmo", tune takes a single-objective algorithm
// and pareto the algorithm of its method.
bool PagmoStudyRules(const Study& study, const OptionsCheck& check);

}  // namespace scaratune
