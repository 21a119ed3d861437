// Readers and writers of single study-file blocks, internal to the spec layer:
// one file per block (spec_sensor.cc, spec_log.cc, spec_term.cc, spec_uncertainty.cc, spec_ceres.cc), each with its
// read and write side by side. spec.cc calls them.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_reader.h"
#include "core/options_check.h"
#include "scaratune/study/spec.h"
#include "study/study_rules.h"

namespace scaratune {

// Reports a rule broken (IsValid's `error` and `field`, the field's path
// below the block `j` read at pointer `p`) as a SpecError at the field's
// pointer, in the rule's words: "torque_limit/1" addresses an element only
// where the JSON holds an array there, and a rule that ends ", got <value>"
// with the value as the options hold it shows it as the file gives it.
[[noreturn]] void ReportRule(const JsonReader& r, const std::string& error, const std::string& field,
                             const nlohmann::json& j, const std::string& p);

// The library's own rules for an options struct (its IsValid, which the
// library also checks on entry), reported at the pointer of the field they name.
template <typename Options>
inline void CheckOptions(const JsonReader& r, const Options& options, const nlohmann::json& j, const std::string& p) {
  std::string error, field;
  if (!options.IsValid(&error, &field)) ReportRule(r, error, field, j, p);
}

// The same for a rule across blocks (study_rules.h), a function of an OptionsCheck.
template <typename Rule>
inline void CheckRules(const JsonReader& r, const Rule& rule, const nlohmann::json& j, const std::string& p) {
  std::string error, field;
  if (!rule(OptionsCheck(&error, &field))) ReportRule(r, error, field, j, p);
}

// A per-joint pair of finite numbers ([j1, j2] or one for both); their range is the options' IsValid.
inline std::array<double, 2> NumberPair(const JsonReader& r, const nlohmann::json& j, const std::string& p) {
  if (j.is_number()) {
    const double v = r.Number(j, p);
    return {v, v};
  }
  if (!j.is_array() || j.size() != 2) r.Expected(p, j, "a number or an array of 2 (one per joint)");
  return r.Array<2>(j, p, [&](const nlohmann::json& v, const std::string& q) { return r.Number(v, q); });
}

// The plant block as written in resolved documents.
nlohmann::json PlantJson(const PlantOptions& plant);

// The robot fields of a plant block or of an object "controller_model" at
// pointer `p` (spec_robot.cc): "robot", "gravity", "tip", "payload". Fields
// left out keep `base`'s (a scenario's override of the study's robot); without
// a base "robot" is required. The URDF is opened relative to the study file
// (r.file()); its errors, a robot of other than 2 moving joints and a payload
// that breaks a rule are reported at their pointers.
bool HasRobotFields(const nlohmann::json& j);
std::shared_ptr<const UrdfRobot> ReadRobot(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                                           const UrdfRobot* base);
nlohmann::json RobotJson(const UrdfRobot& robot);

// scenarios[i].sensor at pointer `p`.
void ReadSensor(const JsonReader& r, const nlohmann::json& j, const std::string& p, SensorOptions* sensor);
nlohmann::json SensorJson(const SensorOptions& sensor);

// The top-level "log" block at pointer `p` (spec_log.cc); the scenarios are read.
void ReadLog(const JsonReader& r, const nlohmann::json& j, const std::string& p, const Study& study, LogOptions* log);
nlohmann::json LogJson(const LogOptions& log);

// The top-level "identification" block at pointer `p` (spec_identification.cc):
// paths resolved against `study_file`'s folder, the robot read for the unknowns'
// names; without a "robot", the plant's URDF file and gravity (`plant_robot`).
void ReadIdentification(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                        const std::string& study_file, const UrdfRobot* plant_robot, IdentificationOptions* o);
nlohmann::json IdentificationJson(const IdentificationOptions& o);

// tuning.optimizer with `"library": "ceres"`, at pointer `p` (spec_ceres.cc).
void ReadCeresOptimizer(const JsonReader& r, const nlohmann::json& j, const std::string& p, const Study& study,
                        OptimizerOptions* o);

// A scenario name, a list of names, or "all", at pointer `p`.
std::vector<std::size_t> ReadScenarioSelection(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                                               const Study& study);
// One objective term (or constraint) of a tuning or pareto block at pointer
// `p` (spec_term.cc); terms "over": "uncertainty" need study.uncertainty read.
MetricTerm ReadTerm(const JsonReader& r, const nlohmann::json& j, const std::string& p, const Study& study,
                    bool constraint);

// The top-level "uncertainty" block; the study's scenarios and controllers are read.
void ReadUncertainty(const JsonReader& r, const nlohmann::json& j, const std::string& p, Study* study);
nlohmann::json UncertaintyJson(const UncertaintyOptions& u);

}  // namespace scaratune
