// Readers and writers of single study-file blocks, internal to the spec layer:
// one file per block (spec_sensor.cc, spec_term.cc, spec_uncertainty.cc, spec_ceres.cc), each with its
// read and write side by side. spec.cc calls them.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_reader.h"
#include "scaratune/study/spec.h"

namespace scaratune {

// Reports the library's own rule for an options struct (its IsValid, which the
// library also checks on entry) at the pointer of the field it names, with the
// value found there. `keys` maps a member name to its JSON key where they differ.
template <typename Options>
inline void CheckOptions(const JsonReader& r, const Options& options, const nlohmann::json& j, const std::string& p,
                         const std::map<std::string, std::string>& keys = {}) {
  std::string error, field;
  if (options.IsValid(&error, &field)) return;
  const std::size_t slash = field.find('/');
  const std::string member = field.substr(0, slash);
  const auto key = keys.find(member);
  std::string token = key == keys.end() ? member : key->second;
  if (slash != std::string::npos) {
    // "torque_limit/1" addresses an element only where the JSON holds an array.
    const nlohmann::json::json_pointer element("/" + token + field.substr(slash));
    if (j.is_object() && j.contains(element)) token += field.substr(slash);
  }
  const nlohmann::json::json_pointer at("/" + token);
  r.Fail(p + "/" + token, error + (j.is_object() && j.contains(at) ? ", got " + Shown(j[at]) : std::string()));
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

// scenarios[i].sensor at pointer `p`; `sample_time` is the scenario's (a
// sensor belongs to a sampled controller).
void ReadSensor(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                const std::optional<double>& sample_time, SensorOptions* sensor);
nlohmann::json SensorJson(const SensorOptions& sensor);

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
