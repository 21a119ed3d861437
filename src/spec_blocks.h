// Readers and writers of single study-file blocks, internal to the spec layer:
// one file per block (spec_sensor.cc, spec_term.cc, spec_uncertainty.cc), each with its
// read and write side by side. spec.cc calls them.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "json_reader.h"
#include "scaratune/spec.h"

namespace scaratune {

// The plant block as written in resolved documents.
nlohmann::json PlantJson(const PlantOptions& plant);

// scenarios[i].sensor at pointer `p`; `sample_time` is the scenario's (a
// sensor belongs to a sampled controller).
void ReadSensor(const JsonReader& r, const nlohmann::json& j, const std::string& p,
                const std::optional<double>& sample_time, SensorOptions* sensor);
nlohmann::json SensorJson(const SensorOptions& sensor);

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
